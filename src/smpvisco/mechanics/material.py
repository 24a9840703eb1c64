"""Finite-deformation viscoelastic material of the paper (eqs. 1-2): stress, update, tangent.

Model (Xiao, Guo & Nguyen 2015, eq. 1 multiplied by J; Reese & Govindjee 1998):

    Kirchhoff stress   tau = G_eq dev(b_bar) + sum_i G_i dev(b_bar_e,i) + J p(J) 1
    b = F F^T,  b_bar = J^(-2/3) b,  b_e,i = F C_v,i^(-1) F^T,  b_bar_e,i = J^(-2/3) b_e,i
    p(J) = kappa (J^2 - 1) / (2 J)                                     (eq. 1, elastic)

    flow rule (eq. 2, sign fixed):  -1/2 L_v(b_e,i) b_e,i^(-1) = dev(tau_i) / (2 eta_i a(T)),
    eta_i = tau_i G_i  (the paper's nu_i^ref; tau_i = relaxation time at T_ref).

Only the isochoric part flows, so det C_v,i^(-1) = 1 and J_e,i = J.

The step is integrated by the exponential map (backward Euler in principal logarithmic
elastic strains) with its consistent tangent, by two routes with the same results to
round-off: the compiled kernel (:mod:`smpvisco.mechanics.kernel`, the default) and the
vectorised NumPy reference (:mod:`smpvisco.mechanics.material_reference`, whose module
docstring derives the integrator and the tangent). This module holds the model's
parameters and the calls: :func:`evaluate` in the contract layout,
:func:`evaluate_point_first` on the FE's storage, :class:`PointEvaluator` for the strip
driver's single point.

Array layout (CONTRIBUTING.md, "Array layout"): tensors (3, 3, *shape), branch tensors
(N, 3, 3, *shape), tangent (3, 3, 3, 3, *shape) with A[i, J, k, L] = dP_iJ / dF_kL.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from smpvisco.identification.prony import PronySeries
from smpvisco.mechanics import kernel
from smpvisco.mechanics import material_reference as reference
from smpvisco.mechanics.branch_update import NON_POSITIVE_J, NOT_CONVERGED, NOT_POSITIVE_DEFINITE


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
    def from_prony(cls, card: PronySeries | dict) -> ViscoelasticMaterial:
        """Build from a material card: a :class:`PronySeries`, or the prony.json dict read
        from a file (keys G_eq, kappa, G, tau)."""
        if isinstance(card, PronySeries):
            # copies, as from the dict: the card's arrays stay its own
            return cls(
                G_eq=float(card.G_eq),
                kappa=float(card.kappa),
                G=np.array(card.G, dtype=float),
                tau=np.array(card.tau, dtype=float),
            )
        d = card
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
        vectorised reference route of :mod:`smpvisco.mechanics.material_reference`;
        None: :func:`default_backend`.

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
    points = _evaluate_compiled if backend == "compiled" else reference.evaluate_points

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
        parts = reference.evaluate_chunked(mat, (Fp, Cv, dtp), volumetric, tangent)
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


BACKENDS = ("compiled", "numpy")
_BACKEND_ENV = "SMPVISCO_MATERIAL_BACKEND"


def default_backend() -> str:
    """The backend used when :func:`evaluate` is called without one: "compiled", unless the
    environment variable ``SMPVISCO_MATERIAL_BACKEND`` says "numpy" (used by the benchmarks
    to time the reference route through unchanged callers)."""
    return os.environ.get(_BACKEND_ENV, "compiled")


def _evaluate_compiled(mat, Fp, Cv, dt, volumetric, tangent):
    """The numba kernel on point-first arrays; same outputs and errors as the
    reference route."""
    return evaluate_point_first(mat, Fp, Cv, dt, volumetric=volumetric, tangent=tangent)


def kernel_params(mat: ViscoelasticMaterial, limits: tuple = (0.0, np.inf)) -> tuple:
    """The compiled kernel's ``params`` for ``mat`` (``kernel.evaluate_points``): moduli,
    relaxation times, kappa, the local Newton's controls and the pruning ``limits``
    (k_frozen, k_relaxed; (0, inf) is the exact update)."""
    return (
        mat._moduli,
        mat.tau,
        mat.kappa,
        (reference.STEP_TOL, reference.MAX_STEP, reference.MAX_ITER),
        (reference.EQUAL_EIG_RTOL, float(limits[0]), float(limits[1])),
    )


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
    # Contiguous and writable (a copy only when not): numba types a read-only array apart
    # from a writable one, so a read-only input (evaluate's broadcast dt_reduced, a
    # caller's frozen array) would compile the whole kernel a second time.
    inputs = tuple(np.require(x, float, ("C", "W")) for x in (F, state, dt_reduced))
    params = kernel_params(mat, limits)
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
    if status == NON_POSITIVE_J:
        J = np.linalg.det(F)
        raise ValueError(f"det F must be positive; smallest value {np.min(J):.3e}")
    if status == NOT_POSITIVE_DEFINITE:
        raise ValueError("trial elastic left Cauchy-Green tensor is not positive definite")
    if status == NOT_CONVERGED:
        raise RuntimeError(
            f"material return map did not converge in {reference.MAX_ITER} Newton iterations "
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
        self._params = kernel_params(mat)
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
