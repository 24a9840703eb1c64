"""Q1/P0 mean-dilatation finite-deformation mechanics on trilinear hexahedra.

Kinematics: the displacement is u = H X + w with w periodic (see ``periodic``) and H the
macroscopic in-plane displacement gradient (zero when the in-plane cell size is fixed), so
F = I + H + Grad w at every Gauss point (2 x 2 x 2 rule on ``skfem.ElementHex1``).

Energy (Simo, Taylor and Pister 1985; the paper's eq. 1 split): per element e of reference
volume V_e,

    Pi = sum_e [ int_e W_iso(F) dV + V_e U(theta_e) ],   theta_e = (1 / V_e) int_e J dV,

with U'(theta) = p(theta) = kappa (theta^2 - 1) / (2 theta) (eq. 1's volumetric term) and
W_iso the isochoric (equilibrium + Maxwell branch) response of ``smpvisco.mechanics.material`` with
``volumetric=False``. The element-constant dilatation theta_e removes volumetric locking
(kappa / G exceeds 1e3 in the rubbery state). Its first variation gives the effective
first Piola-Kirchhoff stress  P = P_iso + p(theta_e) J F^-T  and its second variation the
element tangent

    K_e = int B^T [A_iso + p(theta_e) d(J F^-T)/dF] B dV + (U''(theta_e) / V_e) g_e g_e^T,
    g_e = int B^T (J F^-T) dV,

where the rank-one term is what remains of the element pressure and dilatation after
static condensation (both element-constant). For a viscoelastic material W_iso is the
algorithmic (incremental) response of the exponential-map update, and A_iso its consistent
tangent.

Global assembly scatters the element vectors/matrices straight into the reduced (periodic,
Dirichlet-eliminated) numbering with a sparsity pattern and scatter map computed once.

Why these kernels and not scikit-fem's ``BilinearForm``/``LinearForm`` + ``asm``: scikit-fem
still supplies the mesh, the Q1 basis, the quadrature and the reference gradients
(``discretise``); only the integration loop is written here. The same weak form written
with scikit-fem's forms (the material tangent as a ``BilinearForm``, the condensed
mean-dilatation term as a mixed Q1-P0 ``BilinearForm`` B with B diag(p'/V_e) B^T, the
periodic reduction T^T K T) gives the same residual and tangent to round-off
(tests/test_fe_skfem.py, relative 1e-13). Measured by benchmarks/bench_fe_assembly.py in
one run (CPU s per residual + tangent, 2-core machine, 27-term card, compressed state):

    mesh            material point   hand-written kernels   scikit-fem asm route   ratio
    default (512)        0.196              0.024                  0.809            34x
    ci (128)             0.074              0.006                  0.303            51x

With the material point (shared) the whole evaluation is 4.6x faster (0.22 s against
1.00 s on the default mesh). scikit-fem's ``asm`` loops over the 24 x 24 local basis pairs
and evaluates the form once per pair; the kernels here contract the Gauss-point tangent
with the gradients in two batched matrix products per element block. Scattering straight
into the reduced CSC pattern also skips the full matrix and the T^T K T product.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementHex1

from smpvisco.fe.mesh import CellMesh
from smpvisco.mechanics import material as m


@dataclass(frozen=True)
class Constitutive:
    """The material as the FE solver sees it.

    ``isochoric(F, state, dt_reduced, tangent) -> (P, A, new_state)`` with F (3, 3, *shape),
    P (3, 3, *shape), A (3, 3, 3, 3, *shape) or None; ``pressure(J)``, ``dpressure(J)``;
    ``initial_state(shape)``; ``shear_modulus`` (instantaneous, for force scales) and
    ``bulk_modulus``. The state is opaque to the FE: only ``initial_state`` and
    ``isochoric`` know its layout.
    """

    isochoric: Callable
    pressure: Callable
    dpressure: Callable
    initial_state: Callable
    shear_modulus: float
    bulk_modulus: float
    n_branches: int = 0


def constitutive_from_material(
    mat,
    prune: bool = True,
    k_frozen: float = 1e-9,
    k_relaxed: float = 1e9,
    backend: str | None = None,
    *,
    threads: int = 1,
) -> Constitutive:
    """Wrap a ``smpvisco.mechanics.material.ViscoelasticMaterial`` (isochoric part from the
    material).

    Parameters
    ----------
    mat : ViscoelasticMaterial
    prune : bool
        Branch pruning, exact in the limits: in a step with reduced-time increment dt_r,
        branch i has k_i = dt_r/(2 tau_i). k_i < ``k_frozen``: the branch is elastic over
        the step (the material's own k = 0 limit: b_e = F C_v^-1 F^T, C_v^-1 unchanged,
        error O(k_i)), and all such branches are one elastic sum G_i C_v,i^-1. k_i >
        ``k_relaxed``: fully relaxed (the k = inf limit: no stress, error O(1/k_i)),
        C_v^-1 = J^(2/3) C^-1. The others take the full update. At 40 degC nearly all of
        the ~27 branches are frozen, at 160 degC a third are relaxed, so a step costs a
        fraction of the full evaluation (benchmarks/bench_membrane.py).
    k_frozen, k_relaxed : float
        The pruning limits.
    backend : {"compiled", "numpy"} or None
        "compiled" (default, see ``material.default_backend``): the numba kernel of
        ``smpvisco.mechanics.kernel`` called on the FE's point-first arrays; the material
        state is then stored point-first, (n_el, n_q, N, 3, 3), so that no array is
        transposed. "numpy": the reference route through ``material.evaluate`` (state in the
        material's layout (N, 3, 3, n_el, n_q); frozen branches lumped into one).
    threads : int
        Threads sharing the Gauss points in the compiled route
        (``kernel.evaluate_points_threaded``: bitwise the results of one thread, the thread
        count set for each call only); the "numpy" route ignores it.

    Returns
    -------
    Constitutive
    """
    backend = m.default_backend() if backend is None else backend
    if backend not in m.BACKENDS:
        raise ValueError(f"backend must be one of {m.BACKENDS}, got {backend!r}")
    if backend == "numpy":
        return _numpy_constitutive(mat, prune, k_frozen, k_relaxed)
    limits = (k_frozen, k_relaxed) if prune else (0.0, np.inf)
    if not (isinstance(threads, int | np.integer) and threads >= 1):
        raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
    kernel = _CompiledIsochoric(mat, limits, int(threads))
    G = np.atleast_1d(np.asarray(mat.G, dtype=float))
    return Constitutive(
        isochoric=kernel,
        pressure=lambda J: m.pressure(mat, J),
        dpressure=lambda J: m.dpressure_dJ(mat, J),
        initial_state=kernel.initial_state,
        shear_modulus=float(mat.G_eq + G.sum()),
        bulk_modulus=float(mat.kappa),
        n_branches=int(G.size),
    )


class _CompiledIsochoric:
    """``Constitutive.isochoric`` on the numba kernel with point-first state storage.

    F, P and A keep the contract layout (3, 3, *shape) as views of point-first arrays, so
    ``element_response`` (which works point-first) copies nothing.
    """

    def __init__(self, mat, limits, threads=1):
        self.mat = m.ViscoelasticMaterial(mat.G_eq, 0.0, mat.G, mat.tau)
        self.limits = limits
        self.threads = threads
        self.evaluate = m.evaluate_point_first

    def initial_state(self, shape):
        shape = (int(shape),) if np.isscalar(shape) else tuple(int(s) for s in shape)
        return np.broadcast_to(np.eye(3), shape + (self.mat.n_branches, 3, 3)).copy()

    def __call__(self, F, state, dt_reduced, tangent):
        shape = F.shape[2:]
        n, N = int(np.prod(shape, dtype=int)), self.mat.n_branches
        state = np.asarray(state, dtype=float)
        if N == 0:  # nothing to store: accept any empty state (e.g. the material's layout)
            state = np.empty(shape + (0, 3, 3))
        if state.shape != shape + (N, 3, 3):
            raise ValueError(
                f"state must have the point-first shape {shape + (N, 3, 3)} of "
                f"Constitutive.initial_state, got {state.shape}"
            )
        dt = np.broadcast_to(np.asarray(dt_reduced, dtype=float), shape).reshape(n)
        if np.any(np.isnan(dt)) or np.any(dt < 0):
            raise ValueError("dt_reduced must be >= 0 (inf allowed for fully relaxed branches)")
        P, A, _, new_state, _, _ = self.evaluate(
            self.mat,
            np.moveaxis(F, (0, 1), (-2, -1)).reshape(n, 3, 3),
            state.reshape(n, N, 3, 3),
            dt,
            volumetric=False,
            tangent=tangent,
            branch_stress=False,
            limits=self.limits,
            threads=self.threads,
        )
        P = np.moveaxis(P.reshape(shape + (3, 3)), (-2, -1), (0, 1))
        if tangent:
            A = np.moveaxis(A.reshape(shape + (3, 3, 3, 3)), (-4, -3, -2, -1), (0, 1, 2, 3))
        return P, A, new_state.reshape(shape + (N, 3, 3))


def _numpy_constitutive(mat, prune, k_frozen, k_relaxed) -> Constitutive:
    """The reference route: ``material.evaluate`` with backend "numpy" (see above)."""
    G = np.atleast_1d(np.asarray(mat.G, dtype=float))
    tau = np.atleast_1d(np.asarray(mat.tau, dtype=float))

    def run(sub, F, state, dt_reduced, tangent):
        return m.evaluate(
            sub, F, state, dt_reduced, volumetric=False, tangent=tangent, backend="numpy"
        )

    def full(F, state, dt_reduced, tangent):
        r = run(mat, F, state, dt_reduced, tangent)
        return r.P, (r.A if tangent else None), r.state

    def pruned(F, state, dt_reduced, tangent):
        if G.size == 0 or np.ndim(dt_reduced) != 0:
            return full(F, state, dt_reduced, tangent)
        with np.errstate(divide="ignore"):
            k = float(dt_reduced) / (2.0 * tau)
        frozen = k < k_frozen
        relaxed = k > k_relaxed
        active = ~(frozen | relaxed)
        sub = m.ViscoelasticMaterial(mat.G_eq, 0.0, G[active], tau[active])
        r = run(sub, F, state[active], dt_reduced, tangent)
        P, A = r.P, r.A
        new_state = state.copy()
        new_state[active] = r.state
        if frozen.any():
            Gf = G[frozen].sum()
            Cf = np.einsum("n,n...->...", G[frozen] / Gf, state[frozen])
            scale = np.cbrt(np.linalg.det(np.moveaxis(Cf, (0, 1), (-2, -1))))
            lump = m.ViscoelasticMaterial(0.0, 0.0, np.array([Gf]), np.array([1.0]))
            rf = run(lump, F, (Cf / scale)[None], 0.0, tangent)
            P = P + scale * rf.P
            if tangent:
                A = A + scale * rf.A
        if relaxed.any():
            Fp = np.moveaxis(F, (0, 1), (-2, -1))
            J = np.linalg.det(Fp)
            Cinv = np.linalg.inv(np.swapaxes(Fp, -1, -2) @ Fp) * np.cbrt(J * J)[..., None, None]
            new_state[relaxed] = np.moveaxis(Cinv, (-2, -1), (0, 1))[None]
        return P, (A if tangent else None), new_state

    return Constitutive(
        isochoric=pruned if prune else full,
        pressure=lambda J: m.pressure(mat, J),
        dpressure=lambda J: m.dpressure_dJ(mat, J),
        initial_state=lambda shape: m.initial_state(mat, shape),
        shear_modulus=float(mat.G_eq + G.sum()),
        bulk_modulus=float(mat.kappa),
        n_branches=int(G.size),
    )


@dataclass(frozen=True)
class Discretisation:
    """Gauss-point data of the reference configuration, element-major."""

    conn: np.ndarray  # (n_el, 8) node ids in skfem order
    grads: np.ndarray  # (n_el, n_q, 8, 3) dN_a / dX_J
    dx: np.ndarray  # (n_el, n_q) quadrature weight x det(dX/dxi)
    volume: np.ndarray  # (n_el,) reference element volume V_e
    points: np.ndarray  # (n_nodes, 3)

    @property
    def n_elements(self) -> int:
        return self.conn.shape[0]

    @property
    def n_quad(self) -> int:
        return self.dx.shape[1]


def discretise(cell: CellMesh | object, intorder: int = 3) -> Discretisation:
    """Trilinear hexahedra with the 2 x 2 x 2 Gauss rule (exact for the Q1 mass integrand)."""
    mesh = cell.mesh if isinstance(cell, CellMesh) else cell
    basis = Basis(mesh, ElementHex1(), intorder=intorder)
    grads = np.stack([basis.basis[a][0].grad for a in range(8)])  # (8, 3, e, q)
    grads = np.ascontiguousarray(grads.transpose(2, 3, 0, 1))
    dx = np.ascontiguousarray(basis.dx)
    if np.any(dx <= 0):
        raise ValueError("mesh has inverted hexahedra (non-positive Jacobian)")
    return Discretisation(
        conn=np.ascontiguousarray(mesh.t.T),
        grads=grads,
        dx=dx,
        volume=dx.sum(axis=1),
        points=mesh.p.T.copy(),
    )


def deformation_gradient(disc: Discretisation, w: np.ndarray, H: np.ndarray | None = None):
    """F (n_el, n_q, 3, 3) from nodal periodic field w (n_nodes, 3) and macro gradient H."""
    we = w[disc.conn]  # (e, 8, 3)
    F = np.einsum("eai,eqaJ->eqiJ", we, disc.grads)
    F += np.eye(3)
    if H is not None:
        F += H
    return F


@dataclass
class ElementResult:
    f: np.ndarray  # (n_el, n_loc) element internal force
    K: np.ndarray | None  # (n_el, n_loc, n_loc)
    state: object  # updated material state (per Gauss point)
    theta: np.ndarray  # (n_el,) element dilatation v_e / V_e
    pressure: np.ndarray  # (n_el,) p(theta_e)
    min_J: float


def material_at_points(disc, constitutive, F, J, *, state, dt_reduced, tangent):
    """The element-mean dilatation and pressure, and the isochoric response at every Gauss
    point: the material step of both assembly routes (NumPy and compiled).

    Parameters
    ----------
    disc : Discretisation
    constitutive : Constitutive
    F, J : numpy.ndarray
        Deformation gradients (e, q, 3, 3) and their determinants (e, q).
    state, dt_reduced, tangent
        As for :func:`element_response`.

    Returns
    -------
    tuple or None
        (theta, p, P_iso, A_iso, new_state) with P_iso, A_iso point-first as the material
        returns them; None when the material rejects the trial (e.g. a non-positive b_e).
    """
    theta = np.einsum("eq,eq->e", J, disc.dx) / disc.volume
    p = np.asarray(constitutive.pressure(theta), dtype=float)
    try:
        P_iso, A_iso, new_state = constitutive.isochoric(
            np.moveaxis(F, (2, 3), (0, 1)), state, dt_reduced, tangent
        )
    except ValueError:
        return None
    return theta, p, P_iso, A_iso, new_state


def element_response(
    disc: Discretisation,
    constitutive: Constitutive,
    w: np.ndarray,
    H: np.ndarray | None,
    macro: np.ndarray,
    *,
    state,
    dt_reduced,
    tangent: bool = True,
) -> ElementResult:
    """Element forces and tangents of the mean-dilatation formulation.

    ``macro`` (n_macro, 3, 3): derivative of F with respect to each macroscopic DOF
    (empty for a fixed cell); element DOFs are 24 nodal ones (node-major) then the macros.
    """
    e, q = disc.dx.shape
    F = deformation_gradient(disc, w, H)
    J = np.linalg.det(F)
    min_J = float(J.min())
    if not np.all(np.isfinite(J)) or min_J <= 0.0:
        return ElementResult(None, None, None, None, None, min_J)
    Finv = np.linalg.inv(F)
    FinvT = np.swapaxes(Finv, -1, -2)
    cof = J[..., None, None] * FinvT
    response = material_at_points(
        disc, constitutive, F, J, state=state, dt_reduced=dt_reduced, tangent=tangent
    )
    if response is None:
        return ElementResult(None, None, None, None, None, min_J)
    theta, p, P_iso, A_iso, new_state = response
    P = np.moveaxis(P_iso, (0, 1), (2, 3)) + p[:, None, None, None] * cof
    dxw = disc.dx[..., None, None]
    fe_nodal = np.einsum("eqiJ,eqaJ->eai", P * dxw, disc.grads).reshape(e, 24)
    n_macro = macro.shape[0]
    if n_macro:
        f_macro = np.einsum("eqiJ,miJ->em", P * dxw, macro)
        f = np.concatenate([fe_nodal, f_macro], axis=1)
    else:
        f = fe_nodal
    if not np.all(np.isfinite(f)):
        return ElementResult(None, None, None, None, None, min_J)
    if not tangent:
        return ElementResult(f, None, new_state, theta, p, min_J)

    dp = np.asarray(constitutive.dpressure(theta), dtype=float)
    A = np.ascontiguousarray(np.moveaxis(A_iso, (0, 1, 2, 3), (2, 3, 4, 5)))
    # d(J F^-T)/dF = J (F^-T_iJ F^-T_kL - F^-T_iL F^-T_kJ), scaled by the element pressure
    # (one outer product; the second term is its (J, L) transpose: the same products, no
    # second einsum and one temporary less)
    geometric = np.einsum("eqiJ,eqkL->eqiJkL", FinvT, FinvT)
    geometric -= geometric.transpose(0, 1, 2, 5, 4, 3)  # numpy buffers the overlapping view
    geometric *= (p[:, None] * J)[..., None, None, None, None]
    A += geometric
    A *= disc.dx[..., None, None, None, None]
    K_nodal = _nodal_stiffness(A, disc.grads)
    g_nodal = np.einsum("eqiJ,eqaJ->eai", cof * dxw, disc.grads).reshape(e, 24)
    if n_macro:
        AG = np.einsum("eqiJkL,mkL->eqiJm", A, macro)
        K_am = np.einsum("eqiJm,eqaJ->eaim", AG, disc.grads).reshape(e, 24, n_macro)
        K_mm = np.einsum("eqiJm,niJ->emn", AG, macro)
        K = np.empty((e, 24 + n_macro, 24 + n_macro))
        K[:, :24, :24] = K_nodal
        K[:, :24, 24:] = K_am
        K[:, 24:, :24] = np.swapaxes(K_am, 1, 2)
        K[:, 24:, 24:] = K_mm
        g = np.concatenate([g_nodal, np.einsum("eqiJ,miJ->em", cof * dxw, macro)], axis=1)
    else:
        K = K_nodal
        g = g_nodal
    K += (dp / disc.volume)[:, None, None] * g[:, :, None] * g[:, None, :]
    return ElementResult(f, K, new_state, theta, p, min_J)


def _nodal_stiffness(A: np.ndarray, grads: np.ndarray) -> np.ndarray:
    """K[e, (a,i), (b,k)] = sum_q dN_a/dX_J A[e,q,i,J,k,L] dN_b/dX_L (A already times dx).

    Two batched matrix products (about 4x faster than one einsum on this machine).
    """
    e, q = A.shape[:2]
    T = np.matmul(A.reshape(e, q, 27, 3), np.swapaxes(grads, 2, 3))  # (e, q, iJk, b)
    T = T.reshape(e, q, 3, 3, 3, 8).transpose(0, 2, 4, 5, 1, 3).reshape(e, 72, q * 3)
    Gq = np.swapaxes(grads, 2, 3).reshape(e, q * 3, 8)  # (e, (q, J), a)
    K = np.matmul(T, Gq).reshape(e, 3, 3, 8, 8)  # (e, i, k, b, a)
    return np.ascontiguousarray(K.transpose(0, 4, 1, 3, 2)).reshape(e, 24, 24)


@dataclass
class ScatterPattern:
    """Reduced-numbering sparsity pattern and the element-entry -> CSC-data map.

    The matrix is built in compressed-column form, the format SuperLU factorises.
    """

    n: int
    indptr: np.ndarray
    indices: np.ndarray
    entry_mask: np.ndarray  # (n_el * n_loc * n_loc,) entries kept (both DOFs free)
    entry_slot: np.ndarray  # CSC data position of each kept entry
    vec_mask: np.ndarray  # (n_el * n_loc,)
    vec_slot: np.ndarray

    @classmethod
    def build(cls, element_map: np.ndarray, n: int) -> ScatterPattern:
        e, n_loc = element_map.shape
        rows = np.repeat(element_map, n_loc, axis=1).ravel()
        cols = np.tile(element_map, (1, n_loc)).ravel()
        mask = (rows >= 0) & (cols >= 0)
        keys = cols[mask].astype(np.int64) * n + rows[mask]  # column-major order
        unique, slot = np.unique(keys, return_inverse=True)
        c = (unique // n).astype(np.int64)
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.add.at(indptr, c + 1, 1)
        indptr = np.cumsum(indptr)
        vmap = element_map.ravel()
        vmask = vmap >= 0
        return cls(
            n=n,
            indptr=indptr.astype(np.int32),
            indices=(unique % n).astype(np.int32),
            entry_mask=mask,
            entry_slot=slot,
            vec_mask=vmask,
            vec_slot=vmap[vmask],
        )

    def matrix(self, Ke: np.ndarray) -> sp.csc_matrix:
        data = np.bincount(
            self.entry_slot, weights=Ke.ravel()[self.entry_mask], minlength=len(self.indices)
        )
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))

    def vector(self, fe: np.ndarray) -> np.ndarray:
        return np.bincount(self.vec_slot, weights=fe.ravel()[self.vec_mask], minlength=self.n)
