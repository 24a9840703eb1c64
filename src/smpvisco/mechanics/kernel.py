"""Compiled (numba) point loop of the viscoelastic material: update, stress and tangent.

The same model and integrator as :mod:`smpvisco.mechanics.material` (whose NumPy route
stays the reference), written as one serial loop over points x branches, so that nothing
is done for a point that does not need it:

- each branch's trial tensor b_e^tr = F C_v^-1 F^T is diagonalised by cyclic Jacobi
  rotations (eigenvalues to high relative accuracy, no LAPACK call per 3 x 3 matrix);
- the local Newton of the return map runs per point and branch until *that* update is
  below the step tolerance (the vectorised route iterates every point of a chunk until
  the slowest one has converged);
- a branch with k = 0 (the equilibrium branch, and every branch in a step with
  dt_reduced = 0) is elastic: its stress G dev(b_bar) and its tangent are linear in
  G b_bar, so all of them are summed into one tensor and closed formulas are used, with no
  eigen-decomposition and no state change (the spectral route returns C_v^-1 with
  round-off only);
- the tangent is accumulated in spatial form, a_imkn with A_iJkL = a_imkn F^-1_Jm F^-1_Ln,
  over the branches (symmetric in (i, m): 6 x 9 entries per branch), and pulled back once
  per point; it is not computed at all when it is not asked for.

Spatial tangent of an elastic sum B = sum_i G_i b_bar_i (derived from b = F C_v^-1 F^T,
b_bar = b / det(b)^(1/3), tau = dev(B)):

    a_imkn = d_ik B_mn + d_mk B_ni - 2/3 (B_im d_kn + d_im B_nk) + 2/9 tr(B) d_im d_kn.

Spectral branches contribute sum_ab c_ab N_aa (x) N_bb + sum_(a<b) theta_ab
(N_ab + N_ba) (x) (x_b N_ab + x_a N_ba) with N_ab = n_a (x) n_b (the module docstring of
``material`` with F^-1 pulled out), and the volumetric part and the geometric term add
kappa J^2 d_im d_kn - tau_in d_mk.

Compilation happens once per checkout and is cached on disk: every compiled function of
the package (this module's and ``fe.assembly_kernel``'s) goes through :func:`cached_njit`,
i.e. ``cache=True``, so the cache lands in ``NUMBA_CACHE_DIR`` if set, else next to the
source in ``__pycache__`` (ignored by git), or, in a read-only checkout, in numba's
per-user cache directory; with none writable, once per process. :func:`warm_up` compiles
or loads it and returns the seconds spent.

Speed: per point the cost is the arithmetic, not its bookkeeping. The helpers are inlined
(``_inline``) and the work arrays are owner-less views of one store (``_buffers``), since
numba updates an array's reference count atomically each time it is bound or passed; on
the 512-hexahedra membrane (4,096 points, 27 branches of which 13 active and 14 relaxed)
the update with the tangent went from 64.5 to 24.3 ms (one thread, CPU), the results
bitwise unchanged.
"""

from __future__ import annotations

import os
import threading
import time

import numba
import numpy as np
from numba import njit, types
from numba.extending import intrinsic

_S2 = 1.0 / np.sqrt(2.0)
_S6 = 1.0 / np.sqrt(6.0)
# Orthonormal basis of the deviatoric plane (the same as material._Q).
_Q = np.array([[_S2, _S6], [-_S2, _S6], [0.0, -2.0 * _S6]])
# (i, m) index pairs of the symmetric first slot of the spatial tangent.
_SYM_I = np.array([0, 1, 2, 0, 0, 1])
_SYM_M = np.array([0, 1, 2, 1, 2, 2])
_PAIRS = np.array([[0, 1], [0, 2], [1, 2]])

# Status codes of the kernel (turned into the reference's exceptions by the caller).
OK = 0
NON_POSITIVE_J = 1
NOT_POSITIVE_DEFINITE = 2
NOT_CONVERGED = 3

_JACOBI_SWEEPS = 50


def cached_njit(fn=None, **options):
    """njit with the on-disk cache; without any writable cache location (numba tries
    NUMBA_CACHE_DIR, the source tree's __pycache__, then the user's cache directory) the
    kernel is compiled once per process instead of failing at import.

    Parameters
    ----------
    fn : callable, optional
        The function to compile (None: return a decorator taking it).
    **options
        Further ``numba.njit`` options.

    Returns
    -------
    numba dispatcher, or a decorator when ``fn`` is None
    """
    if fn is None:
        return lambda f: cached_njit(f, **options)
    try:
        return njit(cache=True, **options)(fn)
    except RuntimeError:
        return njit(**options)(fn)


# error_model="numpy": a float division by zero gives inf/nan instead of raising, so the
# compiled loops carry no zero-divisor branch per division (the kernel checks J > 0 and
# positive eigenvalues itself and reports a status); the arithmetic, hence every result on
# valid input, is bitwise the same.
_jit = cached_njit(error_model="numpy")
# The branch and point helpers are inlined into the point loop at numba's IR level. As
# separate functions every call increfs and decrefs each array it is handed and binds (the
# work buffers travel in tuples: some 20 arrays per branch), an atomic operation each; that
# bookkeeping was about a third of the material update (benchmarks/bench_membrane.py). The
# arithmetic is unchanged, so the results are bitwise those of the separate functions.
# The point loop itself (``_evaluate_range``) is a function called by the serial route and
# once per block by the prange loop (inlined there, the point trips numba's parfor array
# analysis).
_inline = cached_njit(inline="always", error_model="numpy")


@_inline
def _jacobi(a, x, v):
    """Eigenvalues x and eigenvectors v[:, j] of the symmetric 3 x 3 a (a is destroyed).

    Cyclic Jacobi rotations; an off-diagonal entry is set to zero once it is below
    round-off / 100 of both diagonal entries (then a rotation would not change them), so
    the loop ends with the diagonal exact to round-off.
    """
    for i in range(3):
        for j in range(3):
            v[i, j] = 1.0 if i == j else 0.0
    for _ in range(_JACOBI_SWEEPS):
        if a[0, 1] == 0.0 and a[0, 2] == 0.0 and a[1, 2] == 0.0:
            break
        for pq in range(3):
            p = _PAIRS[pq, 0]
            q = _PAIRS[pq, 1]
            apq = a[p, q]
            if apq == 0.0:
                continue
            g = 100.0 * abs(apq)
            if abs(a[p, p]) + g == abs(a[p, p]) and abs(a[q, q]) + g == abs(a[q, q]):
                a[p, q] = 0.0
                a[q, p] = 0.0
                continue
            h = a[q, q] - a[p, p]
            if abs(h) + g == abs(h):
                t = apq / h
            else:
                theta = 0.5 * h / apq
                t = 1.0 / (abs(theta) + np.sqrt(1.0 + theta * theta))
                if theta < 0.0:
                    t = -t
            c = 1.0 / np.sqrt(1.0 + t * t)
            s = t * c
            tau = s / (1.0 + c)
            h = t * apq
            a[p, p] -= h
            a[q, q] += h
            a[p, q] = 0.0
            a[q, p] = 0.0
            r = 3 - p - q
            g = a[r, p]
            h = a[r, q]
            a[r, p] = g - s * (h + g * tau)
            a[p, r] = a[r, p]
            a[r, q] = h + s * (g - h * tau)
            a[q, r] = a[r, q]
            for j in range(3):
                g = v[j, p]
                h = v[j, q]
                v[j, p] = g - s * (h + g * tau)
                v[j, q] = h + s * (g - h * tau)
    for i in range(3):
        x[i] = a[i, i]


@_inline
def _weights(k):
    """w = 1/(1+k), kw = k/(1+k), exact in both limits (material._weights)."""
    if k == np.inf:
        return 0.0, 1.0
    w = 1.0 / (1.0 + k)
    kw = k * w if k < 1.0 else 1.0 / (1.0 + 1.0 / k)
    return w, kw


@_inline
def _jac_inv(z, w, kw, inv):
    """Inverse of w I + 2 kw Q^T diag(z) Q into inv (2 x 2)."""
    s00 = z[0] * _Q[0, 0] * _Q[0, 0] + z[1] * _Q[1, 0] * _Q[1, 0] + z[2] * _Q[2, 0] * _Q[2, 0]
    s01 = z[0] * _Q[0, 0] * _Q[0, 1] + z[1] * _Q[1, 0] * _Q[1, 1] + z[2] * _Q[2, 0] * _Q[2, 1]
    s11 = z[0] * _Q[0, 1] * _Q[0, 1] + z[1] * _Q[1, 1] * _Q[1, 1] + z[2] * _Q[2, 1] * _Q[2, 1]
    a = w + 2.0 * kw * s00
    b = 2.0 * kw * s01
    d = w + 2.0 * kw * s11
    det = a * d - b * b
    inv[0, 0] = d / det
    inv[0, 1] = -b / det
    inv[1, 0] = -b / det
    inv[1, 1] = a / det


@_inline
def _return_map(e_tr, k, tol, out, scratch):
    """Solve w (e - e_tr) + kw dev(exp(2e)) = 0 (material._return_map) for one branch.

    tol = (step tolerance, step limit, iteration limit). Writes e, em = expm1(2e) and the
    inverse Jacobian at the solution into out = (e, em, inv); returns (w, converged, last
    update size). The last update (<= step tolerance) is carried into exp(2e) to first
    order, which is exact to round-off (the neglected term is ~ tolerance^2).
    """
    step_tol, max_step, max_iter = tol
    e, em, inv = out
    z, dq = scratch[0], scratch[1]
    w, kw = _weights(k)
    d0 = e_tr[0] * _Q[0, 0] + e_tr[1] * _Q[1, 0] + e_tr[2] * _Q[2, 0]
    d1 = e_tr[0] * _Q[0, 1] + e_tr[1] * _Q[1, 1] + e_tr[2] * _Q[2, 1]
    den = 1.0 + 2.0 * k
    d0 = d0 / den
    d1 = d1 / den
    if not np.isfinite(d0) or not np.isfinite(d1):
        d0 = 0.0
        d1 = 0.0
    biggest = np.inf
    for _ in range(max_iter):
        for a in range(3):
            e[a] = d0 * _Q[a, 0] + d1 * _Q[a, 1]
            em[a] = np.expm1(2.0 * e[a])
            z[a] = 1.0 + em[a]
        mean = (em[0] + em[1] + em[2]) / 3.0
        r0 = 0.0
        r1 = 0.0
        for a in range(3):
            ra = w * (e[a] - e_tr[a]) + kw * (em[a] - mean)
            r0 += ra * _Q[a, 0]
            r1 += ra * _Q[a, 1]
        _jac_inv(z, w, kw, inv)
        delta0 = -(inv[0, 0] * r0 + inv[0, 1] * r1)
        delta1 = -(inv[1, 0] * r0 + inv[1, 1] * r1)
        biggest = max(abs(delta0), abs(delta1))
        if biggest > max_step:
            delta0 *= max_step / biggest
            delta1 *= max_step / biggest
        d0 += delta0
        d1 += delta1
        if biggest <= step_tol:
            for a in range(3):
                dq[a] = delta0 * _Q[a, 0] + delta1 * _Q[a, 1]
                e[a] = d0 * _Q[a, 0] + d1 * _Q[a, 1]
                em[a] += 2.0 * z[a] * dq[a]
                z[a] = 1.0 + em[a]
            _jac_inv(z, w, kw, inv)
            return w, True, biggest
    return w, False, biggest


@_inline
def _push(Fp, cv, scale, b, fc):
    """b = scale * F cv F^T, symmetrised (fc: 3 x 3 scratch)."""
    for i in range(3):
        for j in range(3):
            fc[i, j] = Fp[i, 0] * cv[0, j] + Fp[i, 1] * cv[1, j] + Fp[i, 2] * cv[2, j]
    for i in range(3):
        for j in range(i, 3):
            v = (
                0.5
                * scale
                * (
                    fc[i, 0] * Fp[j, 0]
                    + fc[i, 1] * Fp[j, 1]
                    + fc[i, 2] * Fp[j, 2]
                    + fc[j, 0] * Fp[i, 0]
                    + fc[j, 1] * Fp[i, 1]
                    + fc[j, 2] * Fp[i, 2]
                )
            )
            b[i, j] = v
            b[j, i] = v


@_inline
def _positive_definite(b):
    """Sylvester's criterion for a symmetric 3 x 3 matrix."""
    minor2 = b[0, 0] * b[1, 1] - b[0, 1] * b[1, 0]
    det = (
        b[0, 0] * (b[1, 1] * b[2, 2] - b[1, 2] * b[2, 1])
        - b[0, 1] * (b[1, 0] * b[2, 2] - b[1, 2] * b[2, 0])
        + b[0, 2] * (b[1, 0] * b[2, 1] - b[1, 1] * b[2, 0])
    )
    return b[0, 0] > 0.0 and minor2 > 0.0 and det > 0.0


@_inline
def _add_dev(b, out, accumulate):
    """out (+)= dev(b)."""
    third = (b[0, 0] + b[1, 1] + b[2, 2]) / 3.0
    for i in range(3):
        for j in range(3):
            v = b[i, j] - third if i == j else b[i, j]
            if accumulate:
                out[i, j] += v
            else:
                out[i, j] = v


@_inline
def _spectral_tangent(x, n, spec, coef, a6, scratch):
    """Add one spectral branch's spatial tangent to a6 (6 x 9).

    spec = (em = expm1(2e), tau_p, inverse Jacobian); coef = (G, w, equal-eigenvalue
    tolerance); scratch = the branch scratch with the rank-one factors (left 6 x 6, right
    6 x 9) last. c_ab = dtau_a/deps_tr,b and theta_ab as in the material module docstring.
    The branch's tangent is six rank-one terms left_r (x) right_r: r = a < 3 the diagonal
    terms N_aa (x) sum_b c_ab N_bb, r = 3 + (a, b) the pair terms; they are built first
    and added to a6 in one pass (one load and store of a6 per entry instead of six).
    """
    em, tau_p, inv = spec
    G, w, eq_rtol = coef
    mq, c = scratch[4], scratch[5]
    left, right = scratch[9], scratch[10]
    for a in range(3):
        for b in range(3):
            mq[a, b] = _Q[a, 0] * (inv[0, 0] * _Q[b, 0] + inv[0, 1] * _Q[b, 1]) + _Q[a, 1] * (
                inv[1, 0] * _Q[b, 0] + inv[1, 1] * _Q[b, 1]
            )
    for b in range(3):
        zm = ((1.0 + em[0]) * mq[0, b] + (1.0 + em[1]) * mq[1, b] + (1.0 + em[2]) * mq[2, b]) / 3.0
        for a in range(3):
            c[a, b] = 2.0 * G * w * ((1.0 + em[a]) * mq[a, b] - zm)
    nn = scratch[8]
    for b in range(3):  # nn[b] = n_b (x) n_b as a 9-vector
        for kk in range(3):
            for m in range(3):
                nn[b, 3 * kk + m] = n[kk, b] * n[m, b]
    for a in range(3):  # diagonal terms: N_aa[im] (sum_b c_ab N_bb[kn])
        for s in range(6):
            left[a, s] = nn[a, 3 * _SYM_I[s] + _SYM_M[s]]
        for t in range(9):
            right[a, t] = c[a, 0] * nn[0, t] + c[a, 1] * nn[1, t] + c[a, 2] * nn[2, t]
    for pq in range(3):
        a = _PAIRS[pq, 0]
        b = _PAIRS[pq, 1]
        xa = x[a]
        xb = x[b]
        gap = xa - xb
        if abs(gap) <= eq_rtol * max(xa, xb):
            theta = 0.5 * (
                c[a, a] / (2.0 * xa)
                + c[b, b] / (2.0 * xb)
                - c[a, b] / (2.0 * xb)
                - c[b, a] / (2.0 * xa)
            )
        else:
            theta = (tau_p[a] - tau_p[b]) / gap
        r = 3 + pq
        for s in range(6):
            i = _SYM_I[s]
            m = _SYM_M[s]
            left[r, s] = theta * (n[i, a] * n[m, b] + n[i, b] * n[m, a])
        for kk in range(3):
            for m in range(3):
                right[r, 3 * kk + m] = xb * n[kk, a] * n[m, b] + xa * n[kk, b] * n[m, a]
    for s in range(6):
        l0, l1, l2 = left[0, s], left[1, s], left[2, s]
        l3, l4, l5 = left[3, s], left[4, s], left[5, s]
        for t in range(9):
            a6[s, t] += (
                l0 * right[0, t]
                + l1 * right[1, t]
                + l2 * right[2, t]
                + l3 * right[3, t]
                + l4 * right[4, t]
                + l5 * right[5, t]
            )


@_inline
def _pull_back(a6, bsum, tau, Finv, kappa_J2, out):
    """A_iJkL = a_imkn F^-1_Jm F^-1_Ln with the elastic sum, volumetric and geometric terms.

    out = (A of the point, two 3 x 3 x 3 x 3 scratch arrays).
    """
    A, full, half = out
    for s in range(6):
        i = _SYM_I[s]
        m = _SYM_M[s]
        for kk in range(3):
            for nn in range(3):
                full[i, m, kk, nn] = a6[s, 3 * kk + nn]
                full[m, i, kk, nn] = a6[s, 3 * kk + nn]
    trb = bsum[0, 0] + bsum[1, 1] + bsum[2, 2]
    for i in range(3):
        for m in range(3):
            dim = 1.0 if i == m else 0.0
            for kk in range(3):
                for nn in range(3):
                    dkn = 1.0 if kk == nn else 0.0
                    v = full[i, m, kk, nn]
                    if i == kk:
                        v += bsum[m, nn]
                    if m == kk:
                        v += bsum[nn, i] - tau[i, nn]
                    v -= 2.0 / 3.0 * (bsum[i, m] * dkn + dim * bsum[nn, kk])
                    v += (2.0 / 9.0 * trb + kappa_J2) * dim * dkn
                    full[i, m, kk, nn] = v
    half[:, :, :, :] = 0.0  # half[i, J, k, n] = sum_m full[i, m, k, n] F^-1_Jm
    for i in range(3):
        for jj in range(3):
            for m in range(3):
                f = Finv[jj, m]
                for kk in range(3):
                    for nn in range(3):
                        half[i, jj, kk, nn] += full[i, m, kk, nn] * f
    for i in range(3):
        for jj in range(3):
            for kk in range(3):
                for ll in range(3):
                    A[i, jj, kk, ll] = (
                        half[i, jj, kk, 0] * Finv[ll, 0]
                        + half[i, jj, kk, 1] * Finv[ll, 1]
                        + half[i, jj, kk, 2] * Finv[ll, 2]
                    )


@_inline
def inverse_and_det(Fp, Finv):
    """Finv = F^-1 by cofactors; returns det F."""
    c00 = Fp[1, 1] * Fp[2, 2] - Fp[1, 2] * Fp[2, 1]
    c01 = Fp[1, 2] * Fp[2, 0] - Fp[1, 0] * Fp[2, 2]
    c02 = Fp[1, 0] * Fp[2, 1] - Fp[1, 1] * Fp[2, 0]
    det = Fp[0, 0] * c00 + Fp[0, 1] * c01 + Fp[0, 2] * c02
    Finv[0, 0] = c00 / det
    Finv[1, 0] = c01 / det
    Finv[2, 0] = c02 / det
    Finv[0, 1] = (Fp[0, 2] * Fp[2, 1] - Fp[0, 1] * Fp[2, 2]) / det
    Finv[1, 1] = (Fp[0, 0] * Fp[2, 2] - Fp[0, 2] * Fp[2, 0]) / det
    Finv[2, 1] = (Fp[0, 1] * Fp[2, 0] - Fp[0, 0] * Fp[2, 1]) / det
    Finv[0, 2] = (Fp[0, 1] * Fp[1, 2] - Fp[0, 2] * Fp[1, 1]) / det
    Finv[1, 2] = (Fp[0, 2] * Fp[1, 0] - Fp[0, 0] * Fp[1, 2]) / det
    Finv[2, 2] = (Fp[0, 0] * Fp[1, 1] - Fp[0, 1] * Fp[1, 0]) / det
    return det


@_inline
def _viscous_branch(Fp, Finv, cv, k, tol, work):
    """Update of one branch by the spectral route: stress, new state, local Newton.

    work = (kinematic buffers (b, x, n, f, e_tr), spectral results (e, em, inv, tau_p),
    scratch). Writes the branch Kirchhoff stress into b (the trial tensor is consumed by
    the eigen-solver) and the new C_v^-1 into f. Returns (status, w, last update).
    """
    kin, spec, scratch = work
    b, x, n, f, e_tr = kin
    e, em, inv, tau_p = spec
    _push(Fp, cv, 1.0, b, scratch[4])
    _jacobi(b, x, n)
    if not (x[0] > 0.0 and x[1] > 0.0 and x[2] > 0.0):
        return NOT_POSITIVE_DEFINITE, 0.0, 0.0
    for a in range(3):
        e_tr[a] = 0.5 * np.log(x[a])
    mean = (e_tr[0] + e_tr[1] + e_tr[2]) / 3.0
    for a in range(3):
        e_tr[a] -= mean
    w, converged, last = _return_map(e_tr, k, tol, (e, em, inv), scratch)
    if not converged:
        return NOT_CONVERGED, w, last
    emean = (em[0] + em[1] + em[2]) / 3.0
    for a in range(3):  # principal Kirchhoff stresses per unit modulus
        tau_p[a] = em[a] - emean
    # new state: F^-1 (sum_a exp(2 eps_a) n_a n_a^T) F^-T, exp(2 eps_a) = exp(2e_a) exp(2 mean)
    vol = np.exp(2.0 * mean)
    fa = scratch[5]
    for a in range(3):
        for r in range(3):
            fa[r, a] = Finv[r, 0] * n[0, a] + Finv[r, 1] * n[1, a] + Finv[r, 2] * n[2, a]
    for r in range(3):
        for s in range(r, 3):
            v = 0.0
            for a in range(3):
                v += (1.0 + em[a]) * vol * fa[r, a] * fa[s, a]
            f[r, s] = v
            f[s, r] = v
    return OK, w, last


@intrinsic
def _data_pointer(typingctx, array):
    """Pointer to the first element of a contiguous array (for ``numba.carray``)."""
    sig = types.CPointer(array.dtype)(array)

    def codegen(context, builder, signature, args):
        return context.make_array(signature.args[0])(context, builder, value=args[0]).data

    return sig, codegen


@_inline
def piece(store, offset, shape):
    """A view of ``store`` without a memory owner, so that numba keeps no reference count
    for it (compiled code only; ``store`` must outlive the view).

    Parameters
    ----------
    store : 1-D contiguous float array
    offset : int
        First element of the view in ``store``.
    shape : tuple of int
        Shape of the view (C order); offset + its size must not exceed ``store.size``.

    Returns
    -------
    array
        The view.
    """
    return numba.carray(_data_pointer(store[offset:]), shape)


# Doubles of _buffers: point 81, branch kinematics 33, spectral results 13, scratch 168
# (90 of them the tangent's rank-one factors), pull-back 162.
BUFFER_SIZE = 457


@_inline
def _buffers(store):
    """Work arrays of one point carved out of ``store`` (BUFFER_SIZE doubles, allocated once
    per point range: a heap allocation per branch would cost more than its arithmetic):
    (point, branch work, pull-back scratch).

    The pieces are views without a memory owner (``numba.carray`` on store's data), so that
    binding and passing them costs no atomic reference-count update: with arrays of their
    own, those updates took about half of the material update's time (several per array
    per branch, the work buffers travelling in tuples). ``store`` must outlive them: it is
    an argument of the function that uses them (:func:`_evaluate_range`).
    """
    point = (
        piece(store, 0, (3, 3)),
        piece(store, 9, (3, 3)),
        piece(store, 18, (3, 3)),
        piece(store, 27, (6, 9)),
    )
    kin = (
        piece(store, 81, (3, 3)),
        piece(store, 90, (3,)),
        piece(store, 93, (3, 3)),
        piece(store, 102, (3, 3)),
        piece(store, 111, (3,)),
    )
    spec = (
        piece(store, 114, (3,)),
        piece(store, 117, (3,)),
        piece(store, 120, (2, 2)),
        piece(store, 124, (3,)),
    )
    scratch = (
        piece(store, 127, (3,)),
        piece(store, 130, (3,)),
        piece(store, 133, (3,)),
        piece(store, 136, (9,)),
        piece(store, 145, (3, 3)),
        piece(store, 154, (3, 3)),
        piece(store, 163, (6,)),
        piece(store, 169, (9,)),
        piece(store, 178, (3, 9)),
        piece(store, 205, (6, 6)),
        piece(store, 241, (6, 9)),
    )
    pull = (piece(store, 295, (3, 3, 3, 3)), piece(store, 376, (3, 3, 3, 3)))
    return point, (kin, spec, scratch), pull


@_inline
def _spectral(Fp, Finv, cv, k, tol, work):
    """The spectral update of one active branch (_viscous_branch), its stress scaled by the
    branch modulus k[1] (k = (k, G)). Returns (status, w, last local-Newton update)."""
    status, w, last = _viscous_branch(Fp, Finv, cv, k[0], tol, work)
    tau_p = work[1][3]
    for a in range(3):
        tau_p[a] *= k[1]
    return status, w, last


@_inline
def _add_principal(n, tau_p, tau, tau_br_row, branch_stress):
    """tau += sum_a tau_p,a n_a n_a^T (and the branch's own stress if asked for)."""
    for r in range(3):
        for s in range(3):
            v = n[r, 0] * tau_p[0] * n[s, 0]
            v += n[r, 1] * tau_p[1] * n[s, 1]
            v += n[r, 2] * tau_p[2] * n[s, 2]
            tau[r, s] += v
            if branch_stress:
                tau_br_row[r, s] = v


@_inline
def _relaxed_state(Finv, iso, out):
    """C_v^-1 of a fully relaxed branch: J^(2/3) C^-1 = F^-1 F^-T / iso."""
    for r in range(3):
        for s in range(3):
            c_rs = Finv[r, 0] * Finv[s, 0] + Finv[r, 1] * Finv[s, 1] + Finv[r, 2] * Finv[s, 2]
            out[r, s] = c_rs / iso


@_inline
def _close_point(Fp, tau, coef, point, outputs, scratch):
    """Elastic sum, volumetric part, P and the pulled-back tangent of one point; False if
    the elastic sum is not positive definite. coef = (J, kappa, volumetric, tangent),
    point = (F^-1, elastic sum C, its push-forward B, a6), outputs = (P row, A row,
    pull-back scratch)."""
    Jp, kappa, volumetric, tangent = coef
    Finv, csum, bsum, a6 = point
    P, A, pull = outputs
    _push(Fp, csum, 1.0 / np.cbrt(Jp * Jp), bsum, scratch)
    if not _positive_definite(bsum) and (bsum[0, 0] != 0.0 or bsum[1, 1] != 0.0):
        return False
    _add_dev(bsum, tau, True)
    if volumetric:
        pv = 0.5 * kappa * (Jp * Jp - 1.0)
        for r in range(3):
            tau[r, r] += pv
    for r in range(3):
        for s in range(3):
            P[r, s] = tau[r, 0] * Finv[s, 0] + tau[r, 1] * Finv[s, 1] + tau[r, 2] * Finv[s, 2]
    if tangent:
        kj2 = kappa * Jp * Jp if volumetric else 0.0
        _pull_back(a6, bsum, tau, Finv, kj2, (A, pull[0], pull[1]))
    return True


@_inline
def _evaluate_point(p, inputs, params, flags, outputs, buffers):
    """One point of :func:`evaluate_points` (arguments as there; buffers from _buffers).

    Writes only row p of the outputs, so points are independent: the serial and the
    parallel loop give bitwise the same results. Returns (status, value) as there.
    """
    F, Cv, dt = inputs
    G_all, tau_r, kappa, tol, limits = params
    eq_rtol, k_frozen, k_relaxed = limits
    volumetric, tangent, branch_stress = flags
    P, A, tau_tot, Cv_new, tau_br, J = outputs
    point, work, pull = buffers
    Finv, csum, _, a6 = point
    scratch = work[2]
    b, x, n, f, _ = work[0]
    e, em, inv, tau_p = work[1]
    Jp = inverse_and_det(F[p], Finv)
    J[p] = Jp
    if not (Jp > 0.0):
        return NON_POSITIVE_J, Jp
    iso = 1.0 / np.cbrt(Jp * Jp)
    tau_tot[p] = 0.0
    a6[:, :] = 0.0
    for r in range(3):
        for s in range(3):
            csum[r, s] = G_all[0] if r == s else 0.0
    for i in range(tau_r.shape[0]):
        k = dt[p] / (2.0 * tau_r[i])
        G = G_all[i + 1]
        if k <= k_frozen:  # elastic over the step: into the elastic sum
            for r in range(3):
                for s in range(3):
                    csum[r, s] += G * Cv[p, i, r, s]
            Cv_new[p, i] = Cv[p, i]
            if branch_stress:
                _push(F[p], Cv[p, i], G * iso, b, scratch[4])
                _add_dev(b, tau_br[p, i], False)
        elif k > k_relaxed:  # fully relaxed: no stress
            _relaxed_state(Finv, iso, Cv_new[p, i])
            if branch_stress:
                tau_br[p, i] = 0.0
        else:
            status, w, last = _spectral(F[p], Finv, Cv[p, i], (k, G), tol, work)
            if status != OK:
                return status, last
            Cv_new[p, i] = f
            _add_principal(n, tau_p, tau_tot[p], tau_br[p, i], branch_stress)
            if tangent:
                _spectral_tangent(x, n, (em, tau_p, inv), (G, w, eq_rtol), a6, scratch)
    coef = (Jp, kappa, volumetric, tangent)
    if not _close_point(F[p], tau_tot[p], coef, point, (P[p], A[p], pull), scratch[4]):
        return NOT_POSITIVE_DEFINITE, 0.0
    return OK, 0.0


@_jit
def _evaluate_range(points, inputs, params, flags, outputs, store):
    """:func:`_evaluate_point` for points points[0] <= p < points[1], in order, with the
    work buffers in ``store`` (BUFFER_SIZE doubles); returns as :func:`evaluate_points`."""
    buffers = _buffers(store)
    for p in range(points[0], points[1]):
        status, value = _evaluate_point(p, inputs, params, flags, outputs, buffers)
        if status != OK:
            return status, p, value
    return OK, -1, 0.0


@_jit
def evaluate_points(inputs, params, flags, outputs):
    """Material response at n points (point-first arrays), the compiled route.

    inputs = (F (n, 3, 3), Cv (n, N, 3, 3), dt (n,)); params = (G_all (N+1,) with G_eq
    first, tau (N,), kappa, (step tolerance, step limit, iteration limit), (equal-eigenvalue
    tolerance, k_frozen, k_relaxed)); flags = (volumetric, tangent, branch stresses);
    outputs = (P (n, 3, 3), A (n, 3, 3, 3, 3) or unused when no tangent, Kirchhoff
    (n, 3, 3), new state (n, N, 3, 3), branch Kirchhoff (n, N, 3, 3) or unused, J (n,)).

    A branch with k = dt / (2 tau) <= k_frozen is elastic over the step (state unchanged,
    stress of b_e = b_e^tr); k > k_relaxed fully relaxed (no stress, C_v^-1 = J^(2/3) C^-1).
    k_frozen = 0 and k_relaxed = inf give the exact update; the FE's branch pruning passes
    its own limits. The elastic branches are summed as G_i J^(-2/3) F C_v,i^-1 F^T.

    Returns (status, point, value): status OK or one of the error codes, the first failing
    point and, for NOT_CONVERGED, the last local-Newton update there.
    """
    n_pts = inputs[0].shape[0]
    return _evaluate_range((0, n_pts), inputs, params, flags, outputs, np.empty(BUFFER_SIZE))


# Blocks per thread of the parallel loop: one set of work buffers per block (an allocation
# per point would cost ~10 % of a point's arithmetic), several blocks per thread handed out
# one at a time (chunk size 1), so that on a loaded machine a thread that is descheduled
# holds up one block and not half of the points (numba's default splits the range evenly).
_BLOCKS_PER_THREAD = 16


@cached_njit(parallel=True, error_model="numpy")
def evaluate_points_parallel(inputs, params, flags, outputs, n_blocks):
    """:func:`evaluate_points` with the points shared by numba's threads (``prange``).

    The same point function on the same inputs, each point writing only its own rows, and
    no reduction across points: the outputs are bitwise those of the serial loop, whatever
    the number of threads (``numba.set_num_threads`` of the caller). On failure the
    reported point is the first failing one in point order, as in the serial loop (the
    outputs of the other points are then undefined, as there).

    Parameters
    ----------
    inputs, params, flags, outputs : tuples
        As in :func:`evaluate_points`.
    n_blocks : int
        Blocks of consecutive points (one set of work buffers each), at least one per
        thread and at most one per point (from the caller: ``numba.get_num_threads`` in a
        compiled function would keep it out of the on-disk cache).

    Returns
    -------
    (status, point, value)
        As in :func:`evaluate_points`.
    """
    # The parallel region takes arrays and scalars only (no nested tuples): unpacked here,
    # packed again per block.
    F, Cv, dt = inputs
    G_all, tau_r, kappa, tol, limits = params
    step_tol, max_step, max_iter = tol
    eq_rtol, k_frozen, k_relaxed = limits
    volumetric, tangent, branch_stress = flags
    P, A, tau_tot, Cv_new, tau_br, J = outputs
    n_pts = F.shape[0]
    n_blocks = max(1, min(n_pts, n_blocks))
    status = np.zeros(n_blocks, dtype=np.int64)
    failed_at = np.zeros(n_blocks, dtype=np.int64)
    value = np.zeros(n_blocks)
    for blk in numba.prange(n_blocks):
        block_inputs = (F, Cv, dt)
        block_params = (
            G_all,
            tau_r,
            kappa,
            (step_tol, max_step, max_iter),
            (eq_rtol, k_frozen, k_relaxed),
        )
        block_flags = (volumetric, tangent, branch_stress)
        block_outputs = (P, A, tau_tot, Cv_new, tau_br, J)
        points = (blk * n_pts // n_blocks, (blk + 1) * n_pts // n_blocks)
        code, at, v = _evaluate_range(
            points, block_inputs, block_params, block_flags, block_outputs, np.empty(BUFFER_SIZE)
        )
        if code != OK:
            status[blk] = code
            failed_at[blk] = at
            value[blk] = v
    for blk in range(n_blocks):
        if status[blk] != OK:
            return status[blk], failed_at[blk], value[blk]
    return OK, -1, 0.0


# The threading layers: numba takes tbb, then omp, then its own workqueue. workqueue is not
# thread-safe (two Python threads launching at once abort the process) and GNU OpenMP is not
# fork-safe (a child forked after a launch hangs in its first one), so a launch is serialised
# by a lock (a concurrent caller takes the serial loop) and a forked child stays serial
# unless the layer is fork-safe.
_LAUNCH_LOCK = threading.Lock()
_launched = {"pid": None}


def _parallel_safe() -> bool:
    pid = _launched["pid"]
    if pid is None or pid == os.getpid():
        return True
    return numba.threading_layer() in ("tbb", "workqueue")


def evaluate_points_threaded(inputs, params, flags, outputs, *, threads: int = 1):
    """:func:`evaluate_points` on ``threads`` threads (:func:`evaluate_points_parallel`).

    One thread, one point, more threads than numba has (``NUMBA_NUM_THREADS``, the number
    of CPUs unless set) capped, a concurrent call from another Python thread or a forked
    child of a process that already launched on a non-fork-safe layer: the serial loop,
    with bitwise the same results. The thread count (and the chunk size 1 of the blocks)
    is set for this call only.

    Parameters
    ----------
    inputs, params, flags, outputs : tuples
        As in :func:`evaluate_points`.
    threads : int
        Threads to use (>= 1).

    Returns
    -------
    (status, point, value)
        As in :func:`evaluate_points`.
    """
    n_threads = min(int(threads), numba.config.NUMBA_NUM_THREADS)
    if n_threads <= 1 or inputs[0].shape[0] < 2 or not _parallel_safe():
        return evaluate_points(inputs, params, flags, outputs)
    if not _LAUNCH_LOCK.acquire(blocking=False):
        return evaluate_points(inputs, params, flags, outputs)
    try:
        previous = numba.get_num_threads()
        numba.set_num_threads(n_threads)
        chunksize = numba.set_parallel_chunksize(1)
        try:
            _launched["pid"] = os.getpid()
            n_blocks = _BLOCKS_PER_THREAD * n_threads
            return evaluate_points_parallel(inputs, params, flags, outputs, n_blocks)
        finally:
            numba.set_parallel_chunksize(chunksize)
            numba.set_num_threads(previous)
    finally:
        _LAUNCH_LOCK.release()


def warm_up() -> float:
    """Compile (or load from the cache) the kernel; returns the seconds it took."""
    t0 = time.perf_counter()
    F = np.eye(3)[None].copy()
    Cv = np.eye(3)[None, None].copy()
    dt = np.ones(1)
    moduli, tau = np.array([1.0, 1.0]), np.array([1.0])
    moduli.setflags(write=False)  # the material's arrays are read-only: same signature
    tau.setflags(write=False)
    params = (moduli, tau, 1.0, (1e-10, 0.5, 60), (1e-8, 0.0, np.inf))
    outputs = (
        np.empty((1, 3, 3)),
        np.empty((1, 3, 3, 3, 3)),
        np.empty((1, 3, 3)),
        np.empty((1, 1, 3, 3)),
        np.empty((1, 1, 3, 3)),
        np.empty(1),
    )
    evaluate_points((F, Cv, dt), params, (True, True, True), outputs)
    return time.perf_counter() - t0
