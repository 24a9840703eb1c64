"""Compiled (numba) element loop of the mean-dilatation assembly, scattering into CSC data.

The same formulation as :func:`smpvisco.fe.assembly.element_response` (whose NumPy route
stays the reference; tests/test_fe_assembly_kernel.py compares the two), written as one
loop over elements and Gauss points that writes every element result straight into the
reduced residual and into the data array of the reduced CSC matrix through a scatter map
computed once per mesh (element DOF pair -> CSC position, -1 where a DOF is eliminated).
No element vector or matrix array is kept, and no temporary of the size of all Gauss-point
tangents is built (the NumPy route builds four: the geometric term, the scaled tangent and
two matrix-product intermediates).

Per Gauss point the loop forms F^-1 and J by cofactors, P = P_iso + p(theta_e) J F^-T and,
with a tangent, A = A_iso + p(theta_e) d(J F^-T)/dF, all times the quadrature weight, and
contracts them with the shape-function gradients (and the macroscopic DOFs' dF/dm); per
element it adds the condensed rank-one term (U''(theta_e) / V_e) g_e g_e^T and scatters.

Measured by benchmarks/bench_membrane.py (one thread, CPU time, medians of 7, 27-term card,
loaded 2-core machine, 2026-12-15): one evaluation outside the material update takes
4.8 ms on the default mesh (512 hexahedra; 8.9 ms before the helpers were inlined and the
work buffers made owner-less views, see ``_assemble_elements``) against 20.8 ms by the
NumPy route, and 18.7 ms (22.5 before) against 74 ms on the 2,048-hexahedra mesh.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from smpvisco.fe.assembly import material_at_points
from smpvisco.mechanics.jit import cached_njit, piece
from smpvisco.mechanics.tensor3 import inverse_and_det

# Gauss-point helpers inlined into the element loop (as the material kernel's helpers: a
# separate call increfs and decrefs every array it is handed, an atomic operation each).
_inline = cached_njit(inline="always")


@cached_njit
def kinematics(conn, grads, w, H, out):
    """F = I + H + Grad w at every Gauss point and J = det F.

    conn (n_el, 8), grads (n_el, n_q, 8, 3), w (n_nodes, 3), H (3, 3);
    out = (F (n_el, n_q, 3, 3), J (n_el, n_q)).
    """
    F, J = out
    for e in range(conn.shape[0]):
        for q in range(grads.shape[1]):
            for i in range(3):
                for jj in range(3):
                    v = 0.0
                    for a in range(8):
                        v += w[conn[e, a], i] * grads[e, q, a, jj]
                    if i == jj:
                        v += 1.0
                    F[e, q, i, jj] = v + H[i, jj]
            Fq = F[e, q]
            J[e, q] = (
                Fq[0, 0] * (Fq[1, 1] * Fq[2, 2] - Fq[1, 2] * Fq[2, 1])
                - Fq[0, 1] * (Fq[1, 0] * Fq[2, 2] - Fq[1, 2] * Fq[2, 0])
                + Fq[0, 2] * (Fq[1, 0] * Fq[2, 1] - Fq[1, 1] * Fq[2, 0])
            )


@_inline
def _point_force(Pw, grads_q, macro, fl):
    """fl += B^T P dx of one Gauss point (nodal DOFs node-major, then the macros)."""
    for a in range(8):
        for i in range(3):
            fl[3 * a + i] += (
                Pw[i, 0] * grads_q[a, 0] + Pw[i, 1] * grads_q[a, 1] + (Pw[i, 2] * grads_q[a, 2])
            )
    for m in range(macro.shape[0]):
        v = 0.0
        for i in range(3):
            for jj in range(3):
                v += Pw[i, jj] * macro[m, i, jj]
        fl[24 + m] += v


@_inline
def _point_tangent(Aw, grads_q, macro, scratch, Kl):
    """Kl += B^T A B dx of one Gauss point (Aw: the tangent already times dx).

    scratch = (AG (3, 3, 3, 8), AM (3, 3, n_macro)).
    """
    AG, AM = scratch
    n_macro = macro.shape[0]
    for i in range(3):
        for jj in range(3):
            for k in range(3):
                for b in range(8):
                    AG[i, jj, k, b] = (
                        Aw[i, jj, k, 0] * grads_q[b, 0]
                        + Aw[i, jj, k, 1] * grads_q[b, 1]
                        + Aw[i, jj, k, 2] * grads_q[b, 2]
                    )
    for a in range(8):
        for i in range(3):
            row = 3 * a + i
            for b in range(8):
                for k in range(3):
                    Kl[row, 3 * b + k] += (
                        grads_q[a, 0] * AG[i, 0, k, b]
                        + grads_q[a, 1] * AG[i, 1, k, b]
                        + grads_q[a, 2] * AG[i, 2, k, b]
                    )
    if n_macro == 0:
        return
    for i in range(3):
        for jj in range(3):
            for m in range(n_macro):
                v = 0.0
                for k in range(3):
                    for ll in range(3):
                        v += Aw[i, jj, k, ll] * macro[m, k, ll]
                AM[i, jj, m] = v
    for a in range(8):
        for i in range(3):
            for m in range(n_macro):
                v = (
                    grads_q[a, 0] * AM[i, 0, m]
                    + grads_q[a, 1] * AM[i, 1, m]
                    + grads_q[a, 2] * AM[i, 2, m]
                )
                Kl[3 * a + i, 24 + m] += v
                Kl[24 + m, 3 * a + i] += v
    for m in range(n_macro):
        for n2 in range(n_macro):
            v = 0.0
            for i in range(3):
                for jj in range(3):
                    v += AM[i, jj, m] * macro[n2, i, jj]
            Kl[24 + m, 24 + n2] += v


@_inline
def _point_terms(inputs, e, q, tangent, work):
    """P dx, (with a tangent) A dx and cof dx of Gauss point (e, q) into work."""
    F, P_iso, A_iso, dx, p = inputs
    Finv, Pw, cof, Aw = work
    Jq = inverse_and_det(F[e, q], Finv)
    wq = dx[e, q]
    pe = p[e]
    for i in range(3):
        for jj in range(3):
            c = Jq * Finv[jj, i]
            cof[i, jj] = c * wq
            Pw[i, jj] = (P_iso[e, q, i, jj] + pe * c) * wq
    if not tangent:
        return
    pJ = pe * Jq
    for i in range(3):
        for jj in range(3):
            for k in range(3):
                for ll in range(3):
                    geo = Finv[jj, i] * Finv[ll, k] - Finv[ll, i] * Finv[jj, k]
                    Aw[i, jj, k, ll] = (A_iso[e, q, i, jj, k, ll] + pJ * geo) * wq


@cached_njit
def assemble(inputs, element, scatter, tangent, outputs):
    """Reduced residual, force scale and CSC data of all elements.

    inputs = (F, P_iso (n_el, n_q, 3, 3), A_iso (n_el, n_q, 3, 3, 3, 3) or unused, dx
    (n_el, n_q), p (n_el,)); element = (grads, macro (n_macro, 3, 3), dp (n_el,),
    volume (n_el,)); scatter = (dof (n_el, n_loc) reduced DOF or -1, slot (n_el, n_loc,
    n_loc) CSC data position or -1); outputs = (r (n,), scale (n,) = sum_e |f_e|, data
    (nnz,)), zeroed here. Returns False if an element force is not finite.
    """
    n_loc = 24 + element[1].shape[0]
    store = np.empty(_store_size(n_loc))
    return _assemble_elements(inputs, element, (scatter, tangent), outputs, store)


@_inline
def _store_size(n_loc):
    """Doubles of the work buffers of :func:`_assemble_elements`."""
    return 2 * n_loc + n_loc * n_loc + 3 * 9 + 81 + 27 * 8 + 9 * max(n_loc - 24, 1)


@cached_njit
def _assemble_elements(inputs, element, options, outputs, store):
    """:func:`assemble` with its work buffers in ``store`` (``_store_size`` doubles), as
    views without a memory owner (``jit.piece``: no atomic reference count per binding;
    ``store``, an argument, outlives them). options = (scatter, tangent)."""
    scatter, tangent = options
    grads, macro, dp, volume = element
    dof, slot = scatter
    r, scale, data = outputs
    n_macro = macro.shape[0]
    n_loc = 24 + n_macro
    r[:] = 0.0
    scale[:] = 0.0
    data[:] = 0.0
    fl = piece(store, 0, (n_loc,))
    gl = piece(store, n_loc, (n_loc,))
    at = 2 * n_loc
    Kl = piece(store, at, (n_loc, n_loc))
    at += n_loc * n_loc
    work = (
        piece(store, at, (3, 3)),
        piece(store, at + 9, (3, 3)),
        piece(store, at + 18, (3, 3)),
        piece(store, at + 27, (3, 3, 3, 3)),
    )
    at += 27 + 81
    scratch = (piece(store, at, (3, 3, 3, 8)), piece(store, at + 216, (3, 3, max(n_macro, 1))))
    finite = True
    for e in range(grads.shape[0]):
        fl[:] = 0.0
        gl[:] = 0.0
        Kl[:, :] = 0.0
        for q in range(grads.shape[1]):
            _point_terms(inputs, e, q, tangent, work)
            _point_force(work[1], grads[e, q], macro, fl)
            if tangent:
                _point_force(work[2], grads[e, q], macro, gl)
                _point_tangent(work[3], grads[e, q], macro, scratch, Kl)
        for alpha in range(n_loc):
            if not np.isfinite(fl[alpha]):
                finite = False
            d = dof[e, alpha]
            if d >= 0:
                r[d] += fl[alpha]
                scale[d] += abs(fl[alpha])
        if not tangent:
            continue
        rank_one = dp[e] / volume[e]
        for alpha in range(n_loc):
            for beta in range(n_loc):
                s = slot[e, alpha, beta]
                if s >= 0:
                    data[s] += Kl[alpha, beta] + rank_one * gl[alpha] * gl[beta]
    return finite


@dataclass(frozen=True)
class ScatterMap:
    """Element DOF pair -> position in the CSC data array of the reduced matrix.

    Built once per mesh from a ``ScatterPattern``; ``slot[e, a, b]`` is -1 when either DOF
    is eliminated (Dirichlet or a periodic image), so that the compiled loop skips it.
    """

    dof: np.ndarray  # (n_el, n_loc) reduced DOF or -1
    slot: np.ndarray  # (n_el, n_loc, n_loc)

    @classmethod
    def from_pattern(cls, element_map: np.ndarray, pattern) -> ScatterMap:
        """The map of ``pattern`` (``assembly.ScatterPattern``) on ``element_map``.

        Parameters
        ----------
        element_map : array (n_el, n_loc)
            Reduced DOF of each element DOF, -1 when eliminated.
        pattern : ScatterPattern

        Returns
        -------
        ScatterMap
        """
        e, n_loc = element_map.shape
        dtype = np.int32 if len(pattern.indices) < np.iinfo(np.int32).max else np.int64
        slot = np.full(e * n_loc * n_loc, -1, dtype=dtype)
        slot[pattern.entry_mask] = pattern.entry_slot
        return cls(
            dof=np.ascontiguousarray(element_map, dtype=np.int64),
            slot=slot.reshape(e, n_loc, n_loc),
        )


def assemble_reduced(pattern, scatter_map: ScatterMap, inputs: tuple, element: tuple, *, tangent):
    """Run :func:`assemble`; returns (r, scale, K or None), or None if a force is not finite.

    Parameters
    ----------
    pattern : assembly.ScatterPattern
        Sparsity pattern (indices, indptr) of the reduced matrix.
    scatter_map : ScatterMap
    inputs, element : tuple
        As in :func:`assemble` (contiguous float arrays; A_iso may be any float array of
        ndim 6 when ``tangent`` is False).
    tangent : bool

    Returns
    -------
    tuple or None
        (residual (n,), per-DOF force scale sum_e |f_e| (n,), K csc_matrix or None).
    """
    n = pattern.n
    r, scale = np.empty(n), np.empty(n)
    data = np.empty(len(pattern.indices) if tangent else 0)
    ok = assemble(inputs, element, (scatter_map.dof, scatter_map.slot), tangent, (r, scale, data))
    if not ok:
        return None
    if not tangent:
        return r, scale, None
    K = sp.csc_matrix((data, pattern.indices, pattern.indptr), shape=(n, n))
    return r, scale, K


@dataclass
class ReducedResult:
    """Assembled response in the reduced numbering (``r`` None: the trial is invalid)."""

    r: np.ndarray | None
    scale: np.ndarray | None
    K: sp.csc_matrix | None
    state: object
    theta: np.ndarray | None
    pressure: np.ndarray | None
    min_J: float


_NO_TANGENT = np.zeros((1, 1, 3, 3, 3, 3))


def reduced_response(disc, constitutive, fields, macro, *, state, dt_reduced, tangent, scatter):
    """The compiled route of ``element_response`` + scatter: straight to r, scale and K.

    Parameters
    ----------
    disc : assembly.Discretisation
    constitutive : assembly.Constitutive (or a wrapper with the same ``isochoric``,
        ``pressure``, ``dpressure``)
    fields : (w (n_nodes, 3), H (3, 3) or None)
        Nodal periodic field and macroscopic displacement gradient.
    macro : array (n_macro, 3, 3)
        dF / d(macroscopic DOF).
    state, dt_reduced
        Material history at the start of the step and the reduced-time increment.
    tangent : bool
    scatter : (assembly.ScatterPattern, ScatterMap)

    Returns
    -------
    ReducedResult
        With ``r`` None when an element is inverted, the material rejects the trial or a
        force is not finite (as ``element_response`` returning ``f`` None).
    """
    w, H = fields
    e, q = disc.dx.shape
    F, J = np.empty((e, q, 3, 3)), np.empty((e, q))
    H = np.zeros((3, 3)) if H is None else np.ascontiguousarray(H, dtype=float)
    kinematics(disc.conn, disc.grads, np.ascontiguousarray(w, dtype=float), H, (F, J))
    min_J = float(J.min())
    invalid = ReducedResult(None, None, None, None, None, None, min_J)
    if not np.all(np.isfinite(J)) or min_J <= 0.0:
        return invalid
    response = material_at_points(
        disc, constitutive, F, J, state=state, dt_reduced=dt_reduced, tangent=tangent
    )
    if response is None:
        return invalid
    theta, p, P_iso, A_iso, new_state = response
    P_iso = np.ascontiguousarray(np.moveaxis(P_iso, (0, 1), (2, 3)))
    if tangent:
        A_iso = np.ascontiguousarray(np.moveaxis(A_iso, (0, 1, 2, 3), (2, 3, 4, 5)))
        dp = np.asarray(constitutive.dpressure(theta), dtype=float)
    else:
        A_iso, dp = _NO_TANGENT, np.zeros(e)
    pattern, scatter_map = scatter
    out = assemble_reduced(
        pattern,
        scatter_map,
        (F, P_iso, A_iso, disc.dx, p),
        (disc.grads, np.ascontiguousarray(macro, dtype=float).reshape(-1, 3, 3), dp, disc.volume),
        tangent=tangent,
    )
    if out is None:
        return invalid
    r, scale, K = out
    return ReducedResult(r, scale, K, new_state, theta, p, min_J)
