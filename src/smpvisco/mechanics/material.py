"""Finite-deformation viscoelastic material of the paper (eqs. 1-2): stress, update, tangent.

Model (Xiao, Guo & Nguyen 2015, eq. 1 multiplied by J; Reese & Govindjee 1998):

    Kirchhoff stress   tau = G_eq dev(b_bar) + sum_i G_i dev(b_bar_e,i) + J p(J) 1
    b = F F^T,  b_bar = J^(-2/3) b,  b_e,i = F C_v,i^(-1) F^T,  b_bar_e,i = J^(-2/3) b_e,i
    p(J) = kappa (J^2 - 1) / (2 J)                                     (eq. 1, elastic)

    flow rule (eq. 2, sign fixed):  -1/2 L_v(b_e,i) b_e,i^(-1) = dev(tau_i) / (2 eta_i a(T)),
    eta_i = tau_i G_i  (the paper's nu_i^ref; tau_i = relaxation time at T_ref).

Only the isochoric part flows, so det C_v,i^(-1) = 1 and J_e,i = J.

Integrator (exponential map = backward Euler in principal logarithmic elastic strains):
the trial elastic left Cauchy-Green tensor b_e^tr = F C_v,n^(-1) F^T is eigen-decomposed,
eps_tr = 1/2 ln(lambda_tr^2), and with k_i = dt_reduced / (2 tau_i),
dt_reduced = integral dt / a(T) over the step,

    eps + k_i * dev(tau_i(eps)) / G_i = eps_tr,        dev(tau_i)/G_i = dev(exp(2 dev eps)).

The trace of eps is preserved exactly; the deviatoric part e = dev(eps) is solved by Newton
in a 2-D orthonormal basis of the deviatoric plane with the residual divided by (1 + k):

    r(e) = w (e - e_tr) + kw dev(exp(2e)),   w = 1/(1+k),  kw = k/(1+k),

whose Jacobian w I + 2 kw Q^T diag(exp(2e)) Q is well conditioned for every k in [0, inf]
(k = 0: frozen branch, b_e = b_e^tr; k = inf: fully relaxed branch, dev(tau_i) = 0).
dev(exp(2e)) is computed with expm1 so that tiny elastic strains (k ~ 1e20) keep full
precision. Then b_e = sum_a exp(2 eps_a) n_a n_a^T and C_v,n+1^(-1) = F^-1 b_e F^-T.

Consistent tangent A = dP/dF, P = tau F^-T (first Piola-Kirchhoff). Each branch's Kirchhoff
stress is an isotropic function of b_e^tr (the equilibrium branch is the same function with
k = 0 and C_v^-1 = 1). With principal values tau_a(x), x_a = lambda_tr,a^2, n_a the eigenvectors,
f_a = F^-1 n_a and M_ab = n_a (x) f_b, the identity F^-1 b_e^tr n_a = x_a f_a gives

    dtau_im/dF_kL F^-1_Jm = sum_ab c_ab M_aa,iJ M_bb,kL
                           + sum_(a!=b) theta_ab (x_b M_ab,iJ M_ab,kL + x_a M_ab,iJ M_ba,kL),

    c_ab = dtau_a/deps_tr,b   (algorithmic moduli, from the inverse of the local Newton Jacobian)
    theta_ab = (tau_a - tau_b)/(x_a - x_b),  or its limit
               1/2 (d_aa - d_ab - d_ba + d_bb), d_ab = c_ab/(2 x_b), for nearly equal x_a, x_b

and A_iJkL = that + kappa J^2 F^-1_Ji F^-1_Lk (volumetric) - P_iL F^-1_Jk.

Array layout (CONTRIBUTING.md, "Array layout"): tensors (3, 3, *shape), branch tensors
(N, 3, 3, *shape), tangent (3, 3, 3, 3, *shape) with A[i, J, k, L] = dP_iJ / dF_kL.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from smpvisco.mechanics import kernel

# Orthonormal basis of the deviatoric plane {v in R^3 : sum v = 0}: columns q1, q2.
_Q = np.array(
    [
        [1.0 / np.sqrt(2.0), 1.0 / np.sqrt(6.0)],
        [-1.0 / np.sqrt(2.0), 1.0 / np.sqrt(6.0)],
        [0.0, -2.0 / np.sqrt(6.0)],
    ]
)
_PDEV = np.eye(3) - 1.0 / 3.0
# Local Newton: the update is accepted as converged when every |delta e| < _STEP_TOL; Newton
# converges quadratically, so the error after that update is ~_STEP_TOL^2, far below the
# 1e-6 finite-difference checks. A step limit keeps the exponential from overshooting.
_STEP_TOL = 1e-10
_MAX_STEP = 0.5
_MAX_ITER = 60
# Relative eigenvalue gap below which theta_ab uses the equal-eigenvalue limit; both routes
# then have a relative error of about this size (round-off / truncation balance at sqrt(eps)).
_EQUAL_EIG_RTOL = 1e-8


@dataclass(frozen=True)
class ViscoelasticMaterial:
    """Equilibrium neo-Hookean branch, N Maxwell branches, elastic volumetric part (MPa, s).

    ``tau`` are the relaxation times at the reference temperature; the shift factor is applied
    by the caller through the reduced-time increment passed to :func:`evaluate`.
    """

    G_eq: float
    kappa: float
    G: np.ndarray
    tau: np.ndarray

    def __post_init__(self):
        G = np.atleast_1d(np.asarray(self.G, dtype=float)).copy()
        tau = np.atleast_1d(np.asarray(self.tau, dtype=float)).copy()
        if G.ndim != 1 or G.shape != tau.shape:
            raise ValueError(f"G and tau must be 1-D of equal length, got {G.shape}, {tau.shape}")
        if not (np.isfinite(self.G_eq) and self.G_eq >= 0):
            raise ValueError(f"G_eq must be finite and >= 0, got {self.G_eq}")
        if not (np.isfinite(self.kappa) and self.kappa >= 0):
            raise ValueError(f"kappa must be finite and >= 0, got {self.kappa}")
        if np.any(~np.isfinite(G)) or np.any(G < 0):
            raise ValueError("branch moduli G must be finite and >= 0")
        if np.any(~np.isfinite(tau)) or np.any(tau <= 0):
            raise ValueError("relaxation times tau must be finite and > 0")
        G.setflags(write=False)
        tau.setflags(write=False)
        object.__setattr__(self, "G", G)
        object.__setattr__(self, "tau", tau)
        object.__setattr__(self, "G_eq", float(self.G_eq))
        object.__setattr__(self, "kappa", float(self.kappa))
        # (G_eq, G_1, ..., G_N) for the compiled kernel, built once (not a dataclass field)
        moduli = np.concatenate([[self.G_eq], G])
        moduli.setflags(write=False)
        object.__setattr__(self, "_moduli", moduli)

    @property
    def n_branches(self) -> int:
        return int(self.G.size)

    @classmethod
    def from_prony(cls, d: dict) -> ViscoelasticMaterial:
        """Build from the prony.json material card (keys G_eq, kappa, G, tau)."""
        missing = [key for key in ("G_eq", "kappa", "G", "tau") if key not in d]
        if missing:
            raise KeyError(f"Prony material card lacks keys {missing}")
        return cls(
            G_eq=float(d["G_eq"]),
            kappa=float(d["kappa"]),
            G=np.asarray(d["G"], dtype=float),
            tau=np.asarray(d["tau"], dtype=float),
        )


@dataclass(frozen=True)
class MaterialResponse:
    """Result of :func:`evaluate`; layouts as in the module docstring."""

    P: np.ndarray
    A: np.ndarray | None
    kirchhoff: np.ndarray
    cauchy: np.ndarray
    state: np.ndarray
    branch_kirchhoff: np.ndarray
    J: np.ndarray


def pressure(mat: ViscoelasticMaterial, J):
    """Volumetric Cauchy pressure of eq. 1: p = kappa (J^2 - 1) / (2 J)."""
    J = np.asarray(J, dtype=float)
    return mat.kappa * (J * J - 1.0) / (2.0 * J)


def dpressure_dJ(mat: ViscoelasticMaterial, J):
    """dp/dJ = kappa (1 + J^-2) / 2."""
    J = np.asarray(J, dtype=float)
    return 0.5 * mat.kappa * (1.0 + 1.0 / (J * J))


def initial_state(mat: ViscoelasticMaterial, shape=()) -> np.ndarray:
    """Virgin state: C_v^-1 = 1 for every branch, array (N, 3, 3, *shape)."""
    shape = (int(shape),) if np.isscalar(shape) else tuple(int(s) for s in shape)
    eye = np.eye(3).reshape((1, 3, 3) + (1,) * len(shape))
    return np.broadcast_to(eye, (mat.n_branches, 3, 3) + shape).copy()


def _to_points_last(a, n_lead):
    """(c1, ..., c_n_lead, *shape) -> (*shape, c1, ..., c_n_lead)."""
    return np.moveaxis(a, tuple(range(n_lead)), tuple(range(-n_lead, 0)))


def _to_points_first(a, n_lead):
    """(*shape, c1, ..., c_n_lead) -> (c1, ..., c_n_lead, *shape)."""
    return np.moveaxis(a, tuple(range(-n_lead, 0)), tuple(range(n_lead)))


def _weights(k):
    """w = 1/(1+k), kw = k/(1+k), exact in both limits k -> 0 and k -> inf."""
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        w = 1.0 / (1.0 + k)
        kw = np.where(k < 1.0, k * w, 1.0 / (1.0 + 1.0 / k))
    return w, kw


def _dev_expm1(e):
    """dev(exp(2e)) with full precision for tiny e (e is deviatoric, last axis = 3)."""
    em = np.expm1(2.0 * e)
    return em - em.mean(axis=-1, keepdims=True)


# Q^T diag(z) Q = z @ _QQ gives the entries (S00, S01, S11) of the symmetric 2x2 matrix.
_QQ = np.stack([_Q[:, 0] * _Q[:, 0], _Q[:, 0] * _Q[:, 1], _Q[:, 1] * _Q[:, 1]], axis=1)


def _jacobian_inverse(z, w, kw):
    """Inverse of the normalised 2-D Jacobian w I + 2 kw Q^T diag(z) Q, as (..., 2, 2)."""
    S = z @ _QQ
    a = w + 2.0 * kw * S[..., 0]
    b = 2.0 * kw * S[..., 1]
    d = w + 2.0 * kw * S[..., 2]
    det = a * d - b * b
    inv = np.empty(z.shape[:-1] + (2, 2))
    inv[..., 0, 0] = d / det
    inv[..., 0, 1] = -b / det
    inv[..., 1, 0] = -b / det
    inv[..., 1, 1] = a / det
    return inv


def _return_map(e_tr, k):
    """Solve w (e - e_tr) + kw dev(exp(2e)) = 0 for deviatoric e; all points at once.

    e_tr: (..., 3) deviatoric trial log strains; k: (...) broadcastable.
    Returns e (..., 3), the inverse of the normalised 2-D Jacobian (..., 2, 2) and w (...).
    """
    w, kw = _weights(k)
    wv, kwv = w[..., None], kw[..., None]
    # Linearised solution (exact at small strain and in both limits) as the starting point.
    with np.errstate(over="ignore", invalid="ignore"):
        d = (e_tr @ _Q) / (1.0 + 2.0 * np.asarray(k)[..., None])
    d = np.where(np.isfinite(d), d, 0.0)
    for _ in range(_MAX_ITER):
        e = d @ _Q.T
        em = np.expm1(2.0 * e)  # keeps full precision of dev(exp(2e)) for tiny e
        z = 1.0 + em
        r = (wv * (e - e_tr) + kwv * (em - em.mean(axis=-1, keepdims=True))) @ _Q
        inv = _jacobian_inverse(z, w, kw)
        delta = -(inv @ r[..., None])[..., 0]
        biggest = np.max(np.abs(delta), axis=-1, keepdims=True)
        if np.any(biggest > _MAX_STEP):
            delta = np.where(
                biggest > _MAX_STEP, delta * (_MAX_STEP / np.maximum(biggest, 1e-300)), delta
            )
        d = d + delta
        if np.all(biggest <= _STEP_TOL):
            break
    else:
        worst = float(np.max(biggest))
        raise RuntimeError(
            f"material return map did not converge in {_MAX_ITER} Newton iterations "
            f"(largest remaining log-strain update {worst:.3e}); check F and dt_reduced"
        )
    e = d @ _Q.T
    return e, _jacobian_inverse(np.exp(2.0 * e), w, kw), w


# Points are processed in chunks of this size: the per-branch work arrays of a chunk stay in
# cache (measured ~2x faster than one pass over 4096 points with 28 branches).
_CHUNK = 256


def evaluate(
    mat: ViscoelasticMaterial,
    F,
    state,
    dt_reduced,
    volumetric: bool = True,
    tangent: bool = True,
    *,
    backend: str | None = None,
) -> MaterialResponse:
    """Stress, updated internal state and consistent tangent for one time step.

    Parameters
    ----------
    mat : ViscoelasticMaterial
    F : array (3, 3, *shape)
        Deformation gradient at the end of the step.
    state : array (N, 3, 3, *shape)
        C_v^-1 of every branch at the start of the step.
    dt_reduced : float or array broadcastable to shape
        Reduced-time increment (0 = elastic/frozen response, inf = fully relaxed branches).
    volumetric : bool
        Include the volumetric part of eq. 1 in the stress and tangent.
    tangent : bool
        Compute the consistent tangent (``A`` is None otherwise).
    backend : {"compiled", "numpy"} or None
        "compiled": the numba kernel of :mod:`smpvisco.mechanics.kernel`; "numpy": the
        vectorised reference route of this module; None: :func:`default_backend`.

    Returns
    -------
    MaterialResponse
        C-contiguous arrays in the contract layout.
    """
    F = np.asarray(F, dtype=float)
    if F.ndim < 2 or F.shape[:2] != (3, 3):
        raise ValueError(f"F must have shape (3, 3, *shape), got {F.shape}")
    shape = F.shape[2:]
    N = mat.n_branches
    state = np.asarray(state, dtype=float)
    if state.shape != (N, 3, 3) + shape:
        raise ValueError(f"state must have shape {(N, 3, 3) + shape}, got {state.shape}")
    dt = _time_steps(dt_reduced, shape)
    backend = default_backend() if backend is None else backend
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    points = _evaluate_compiled if backend == "compiled" else _evaluate_points

    if shape == ():  # single material point (the uniaxial driver): no layout changes
        parts = points(mat, F[None], state[None], dt.reshape(1), volumetric, tangent)
        return _response(parts, ())

    n_pts = int(np.prod(shape, dtype=int))
    Fp = _to_points_last(F, 2).reshape(n_pts, 3, 3)
    Cv = _to_points_last(state, 3).reshape(n_pts, N, 3, 3)
    dtp = dt.reshape(n_pts)
    if backend == "compiled":
        parts = _evaluate_compiled(mat, Fp, Cv, dtp, volumetric, tangent)
    else:
        parts = _evaluate_chunked(mat, (Fp, Cv, dtp), volumetric, tangent)
    return _response(parts, shape)


def _response(parts, shape):
    """MaterialResponse in the contract layout from point-first kernel outputs."""
    P, A, tau_total, Cv_new, tau_br, J = parts
    if shape == ():
        return MaterialResponse(
            P=P[0],
            A=None if A is None else A[0],
            kirchhoff=tau_total[0],
            cauchy=tau_total[0] / J[0],
            state=Cv_new[0],
            branch_kirchhoff=tau_br[0],
            J=J.reshape(()),
        )

    def back(a, n_lead):
        a = a.reshape(shape + a.shape[1:])
        return np.ascontiguousarray(_to_points_first(a, n_lead))

    return MaterialResponse(
        P=back(P, 2),
        A=None if A is None else back(A, 4),
        kirchhoff=back(tau_total, 2),
        cauchy=back(tau_total / J[:, None, None], 2),
        state=back(Cv_new, 3),
        branch_kirchhoff=back(tau_br, 3),
        J=J.reshape(shape),
    )


def _time_steps(dt_reduced, shape):
    """dt_reduced broadcast to the point shape, after the check that it is >= 0."""
    if np.ndim(dt_reduced) == 0:  # the common case: one step for all points, cheap checks
        if not float(dt_reduced) >= 0.0:
            raise ValueError("dt_reduced must be >= 0 (inf allowed for fully relaxed branches)")
        return np.full(shape, float(dt_reduced))
    dt = np.broadcast_to(np.asarray(dt_reduced, dtype=float), shape)
    if np.any(np.isnan(dt)) or np.any(dt < 0):
        raise ValueError("dt_reduced must be >= 0 (inf allowed for fully relaxed branches)")
    return dt


def _evaluate_chunked(mat, points, volumetric, tangent):
    """The NumPy route over chunks of _CHUNK points; points = (F, C_v^-1, dt) point-first."""
    Fp, Cv, dtp = points
    if Fp.shape[0] <= _CHUNK:
        return _evaluate_points(mat, Fp, Cv, dtp, volumetric, tangent)
    chunks = [
        _evaluate_points(
            mat,
            Fp[i : i + _CHUNK],
            Cv[i : i + _CHUNK],
            dtp[i : i + _CHUNK],
            volumetric,
            tangent,
        )
        for i in range(0, Fp.shape[0], _CHUNK)
    ]
    return [
        None if chunks[0][j] is None else np.concatenate([c[j] for c in chunks])
        for j in range(len(chunks[0]))
    ]


BACKENDS = ("compiled", "numpy")
_BACKEND_ENV = "SMPVISCO_MATERIAL_BACKEND"


def default_backend() -> str:
    """The backend used when :func:`evaluate` is called without one: "compiled", unless the
    environment variable ``SMPVISCO_MATERIAL_BACKEND`` says "numpy" (used by the benchmarks
    to time the reference route through unchanged callers)."""
    return os.environ.get(_BACKEND_ENV, "compiled")


def _evaluate_compiled(mat, Fp, Cv, dt, volumetric, tangent):
    """The numba kernel on point-first arrays; same outputs and errors as _evaluate_points."""
    return evaluate_point_first(mat, Fp, Cv, dt, volumetric=volumetric, tangent=tangent)


def evaluate_point_first(
    mat: ViscoelasticMaterial,
    F,
    state,
    dt_reduced,
    *,
    volumetric: bool = True,
    tangent: bool = True,
    branch_stress: bool = True,
    limits: tuple = (0.0, np.inf),
    threads: int = 1,
):
    """The compiled route on point-first arrays (the FE's storage), without layout changes.

    Parameters
    ----------
    mat : ViscoelasticMaterial
    F : array (n, 3, 3)
    state : array (n, N, 3, 3)
        C_v^-1 of every branch at the start of the step, point-first.
    dt_reduced : array (n,)
    volumetric, tangent : bool
        As in :func:`evaluate`.
    branch_stress : bool
        Also return the branch Kirchhoff stresses (else None).
    limits : (k_frozen, k_relaxed)
        Branches with k = dt / (2 tau) <= k_frozen are treated as elastic over the step, with
        k > k_relaxed as fully relaxed (the limits of the exact update; (0, inf) is exact).
    threads : int
        Threads sharing the points (``kernel.evaluate_points_threaded``; bitwise the same).

    Returns
    -------
    tuple
        (P (n, 3, 3), A (n, 3, 3, 3, 3) or None, Kirchhoff (n, 3, 3), new state
        (n, N, 3, 3), branch Kirchhoff (n, N, 3, 3) or None, J (n,)).
    """
    n_pts, N = F.shape[0], mat.n_branches
    outputs = (
        np.empty((n_pts, 3, 3)),
        np.empty((n_pts if tangent else 1, 3, 3, 3, 3)),
        np.empty((n_pts, 3, 3)),
        np.empty((n_pts, N, 3, 3)),
        np.empty((n_pts, N, 3, 3) if branch_stress else (1, 1, 3, 3)),
        np.empty(n_pts),
    )
    inputs = (
        np.ascontiguousarray(F, dtype=float),
        np.ascontiguousarray(state, dtype=float),
        np.ascontiguousarray(dt_reduced, dtype=float),
    )
    params = (
        mat._moduli,
        mat.tau,
        mat.kappa,
        (_STEP_TOL, _MAX_STEP, _MAX_ITER),
        (_EQUAL_EIG_RTOL, float(limits[0]), float(limits[1])),
    )
    flags = (bool(volumetric), bool(tangent), bool(branch_stress))
    status, point, value = kernel.evaluate_points_threaded(
        inputs, params, flags, outputs, threads=threads
    )
    _raise_for_status(status, point, value, inputs[0])
    P, A, tau_total, Cv_new, tau_br, J = outputs
    return (
        P,
        A if tangent else None,
        tau_total,
        Cv_new,
        tau_br if branch_stress else None,
        J,
    )


def _raise_for_status(status, point, value, F):
    """The reference route's exceptions for the kernel's status codes (F: point-first)."""
    if status == kernel.NON_POSITIVE_J:
        J = np.linalg.det(F)
        raise ValueError(f"det F must be positive; smallest value {np.min(J):.3e}")
    if status == kernel.NOT_POSITIVE_DEFINITE:
        raise ValueError("trial elastic left Cauchy-Green tensor is not positive definite")
    if status == kernel.NOT_CONVERGED:
        raise RuntimeError(
            f"material return map did not converge in {_MAX_ITER} Newton iterations "
            f"(largest remaining log-strain update {value:.3e} at point {point}); "
            "check F and dt_reduced"
        )


class PointEvaluator:
    """:func:`evaluate` at one material point with volumetric part and tangent (the strip
    driver's call), the kernel's input and output buffers allocated once per material.

    The same kernel call on the same inputs as :func:`evaluate` (bitwise the same
    results), without the per-call checks, layout changes and allocations, which are about
    a third of a one-point evaluation. With the "numpy" backend it calls :func:`evaluate`.

    Parameters
    ----------
    mat : ViscoelasticMaterial
    """

    def __init__(self, mat: ViscoelasticMaterial):
        self.mat = mat
        N = mat.n_branches
        self._params = (
            mat._moduli,
            mat.tau,
            mat.kappa,
            (_STEP_TOL, _MAX_STEP, _MAX_ITER),
            (_EQUAL_EIG_RTOL, 0.0, np.inf),
        )
        self._inputs = (np.empty((1, 3, 3)), np.empty((1, N, 3, 3)), np.empty(1))
        self._outputs = (
            np.empty((1, 3, 3)),
            np.empty((1, 3, 3, 3, 3)),
            np.empty((1, 3, 3)),
            np.empty((1, N, 3, 3)),
            np.empty((1, N, 3, 3)),
            np.empty(1),
        )

    def __call__(self, F, state, dt_reduced) -> MaterialResponse:
        """Response at F (3, 3) from the branch state (N, 3, 3) over ``dt_reduced``.

        Parameters
        ----------
        F : array (3, 3)
        state : array (N, 3, 3)
        dt_reduced : float

        Returns
        -------
        MaterialResponse
            Arrays owned by the caller (copies of the buffers).
        """
        if default_backend() != "compiled":
            return evaluate(self.mat, F, state, dt_reduced)
        if not float(dt_reduced) >= 0.0:
            raise ValueError("dt_reduced must be >= 0 (inf allowed for fully relaxed branches)")
        Fp, Cv, dt = self._inputs
        Fp[0] = F
        Cv[0] = state
        dt[0] = dt_reduced
        status, point, value = kernel.evaluate_points(
            self._inputs, self._params, (True, True, True), self._outputs
        )
        _raise_for_status(status, point, value, Fp)
        P, A, tau_total, Cv_new, tau_br, J = self._outputs
        return MaterialResponse(
            P=P[0].copy(),
            A=A[0].copy(),
            kirchhoff=tau_total[0].copy(),
            cauchy=tau_total[0] / J[0],
            state=Cv_new[0].copy(),
            branch_kirchhoff=tau_br[0].copy(),
            J=J.reshape(()).copy(),
        )


def _evaluate_points(mat, Fp, Cv, dt, volumetric, tangent):
    """Kernel on point-first arrays: Fp (n, 3, 3), Cv (n, N, 3, 3), dt (n,)."""
    n_pts = Fp.shape[0]
    J = np.linalg.det(Fp)
    if np.any(~(J > 0)):
        raise ValueError(f"det F must be positive; smallest value {np.min(J):.3e}")
    Finv = np.linalg.inv(Fp)

    # Branch 0 is the equilibrium branch: same isotropic function with k = 0, C_v^-1 = 1.
    Cv_all = np.empty((n_pts, mat.n_branches + 1, 3, 3))
    Cv_all[:, 0] = np.eye(3)
    Cv_all[:, 1:] = Cv
    G_all = np.concatenate([[mat.G_eq], mat.G])
    k_all = np.zeros((n_pts, mat.n_branches + 1))
    with np.errstate(invalid="ignore"):
        k_all[:, 1:] = dt[:, None] / (2.0 * mat.tau)

    Fb = Fp[:, None, :, :]
    b_tr = Fb @ Cv_all @ np.swapaxes(Fb, -1, -2)
    b_tr = 0.5 * (b_tr + np.swapaxes(b_tr, -1, -2))
    x, n = np.linalg.eigh(b_tr)  # x (n, N+1, 3), n[..., :, a] = eigenvector a
    if np.any(~(x > 0)):
        raise ValueError("trial elastic left Cauchy-Green tensor is not positive definite")
    eps_tr = 0.5 * np.log(x)
    eps_mean = eps_tr.mean(axis=-1, keepdims=True)
    e_tr = eps_tr - eps_mean

    e, jac_inv, w = _return_map(e_tr, k_all)
    tau_p = G_all[:, None] * _dev_expm1(e)  # principal Kirchhoff stresses (n, N+1, 3)

    nT = np.swapaxes(n, -1, -2)
    tau_br = (n * tau_p[..., None, :]) @ nT  # (n, N+1, 3, 3)
    tau_total = tau_br.sum(axis=1)
    if volumetric:
        tau_total = tau_total + (0.5 * mat.kappa * (J * J - 1.0))[:, None, None] * np.eye(3)
    P = tau_total @ np.swapaxes(Finv, -1, -2)

    # Updated viscous state of the N non-equilibrium branches.
    eps_new = e[:, 1:, :] + eps_mean[:, 1:, :]
    b_e = (n[:, 1:, :, :] * np.exp(2.0 * eps_new)[..., None, :]) @ nT[:, 1:, :, :]
    Fi = Finv[:, None, :, :]
    Cv_new = Fi @ b_e @ np.swapaxes(Fi, -1, -2)
    Cv_new = 0.5 * (Cv_new + np.swapaxes(Cv_new, -1, -2))

    A = None
    if tangent:
        A = _tangent(
            mat,
            G_all,
            spectral=(x, n, e, jac_inv, w, tau_p),
            kinematics=(Finv, J, P),
            volumetric=volumetric,
        )
    return P, A, tau_total, Cv_new, tau_br[:, 1:], J


# The three unordered eigenvalue pairs (a, b), a < b; theta_ab = theta_ba.
_PAIRS_A = np.array([0, 0, 1])
_PAIRS_B = np.array([1, 2, 2])


def _tangent(mat, G_all, *, spectral, kinematics, volumetric):
    """Consistent tangent dP/dF, layout (*shape, 3, 3, 3, 3); see the module docstring.

    spectral = (x, n, e, jac_inv, w, tau_p) of all branches, kinematics = (F^-1, J, P).
    """
    x, n, e, jac_inv, w, tau_p = spectral
    Finv, J, P = kinematics
    z = np.exp(2.0 * e)
    # c = dtau/deps_tr = G * 2 Pdev Z Q * (w Kn^-1) Q^T
    dbeta = 2.0 * _PDEV * z[..., None, :]  # (..., 3, 3): Pdev @ diag(z)
    c = (G_all[:, None, None] * w[..., None, None]) * (dbeta @ _Q @ jac_inv @ _Q.T)
    d = c / (2.0 * x[..., None, :])  # dtau_a / dx_b

    # theta_ab for the three pairs a < b
    a, b = _PAIRS_A, _PAIRS_B
    xa, xb = x[..., a], x[..., b]
    gap = xa - xb
    close = np.abs(gap) <= _EQUAL_EIG_RTOL * np.maximum(xa, xb)
    limit = 0.5 * (d[..., a, a] + d[..., b, b] - d[..., a, b] - d[..., b, a])
    with np.errstate(divide="ignore", invalid="ignore"):
        divided = (tau_p[..., a] - tau_p[..., b]) / gap
    theta = np.where(close, limit, divided)  # (..., nb, 3)

    nT = np.swapaxes(n, -1, -2)  # nT[..., a, i] = n_a,i
    fT = np.swapaxes(Finv[..., None, :, :] @ n, -1, -2)  # fT[..., a, J] = (F^-1 n_a)_J
    lead = x.shape[:-2]
    nb = x.shape[-2]
    # M_ab = n_a (x) f_b as 9-vectors, for the diagonal (a = b) and the three pairs a < b
    Mdiag = (nT[..., :, :, None] * fT[..., :, None, :]).reshape(lead + (nb, 3, 9))
    Mab = (nT[..., a, :, None] * fT[..., b, None, :]).reshape(lead + (nb, 3, 9))
    Mba = (nT[..., b, :, None] * fT[..., a, None, :]).reshape(lead + (nb, 3, 9))

    # A = sum_n [ Mdiag^T c Mdiag + sum_(a<b) theta (M_ab + M_ba) (x) (x_b M_ab + x_a M_ba) ]
    # (the ordered pairs (a, b) and (b, a) of the docstring combined); the rank-one terms of
    # all branches are stacked and contracted by batched matmuls.
    left1 = (np.swapaxes(c, -1, -2) @ Mdiag).reshape(lead + (nb * 3, 9))
    right1 = Mdiag.reshape(lead + (nb * 3, 9))
    left2 = (theta[..., None] * (Mab + Mba)).reshape(lead + (nb * 3, 9))
    right2 = (xb[..., None] * Mab + xa[..., None] * Mba).reshape(lead + (nb * 3, 9))
    A = np.swapaxes(left1, -1, -2) @ right1 + np.swapaxes(left2, -1, -2) @ right2
    A = A.reshape(lead + (3, 3, 3, 3))
    if volumetric:
        A = A + (mat.kappa * J * J)[..., None, None, None, None] * np.einsum(
            "...ji,...lk->...ijkl", Finv, Finv
        )
    A = A - np.einsum("...il,...jk->...ijkl", P, Finv)
    return A
