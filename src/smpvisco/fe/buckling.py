"""Stability monitoring and branch switching onto the buckled (alternating-ellipse) branch.

Why this is needed (docs/fe-membrane.md, "Reaching the buckled branch"): under thickness
compression of the laterally confined cell the symmetric branch (round holes that shrink)
loses stability at about 5 % strain; the smallest eigenvalue of the constrained tangent
crosses zero and its eigenvector is the alternating-ellipse mode, uniform through the
thickness. With the paper's 0.14 % elliptical hole alone, a standard Newton with 0.5 % load
steps steps past the bifurcation and stays on the unstable symmetric continuation.

How the buckled branch is reached here:

1. Monitoring: at every converged step the number of negative eigenvalues of the reduced
   tangent is read off the SuperLU factorisation (negative pivots in symmetric mode, see
   ``newton``). A new negative eigenvalue means the current equilibrium is unstable.
2. Mode: the lowest eigenpairs of the (symmetrised) tangent by shift-invert Lanczos
   (``scipy.sparse.linalg.eigsh``) with a shift *below* the lowest eigenvalue; the shift is
   lowered until K - sigma I has no negative pivot, so clustered negative eigenvalues are not
   missed. Modes with a large through-thickness antisymmetric part (top and bottom hole-wall
   nodes moving oppositely: spurious single-layer Q1/P0 modes beyond ~15 % compression)
   are not followed.
3. Branch switching: from the unstable equilibrium the solution is driven along the mode
   by amplitude control (``switch_branch``: a bordered Newton system with the mode
   amplitude prescribed and a generalised force along the mode as extra unknown), in
   amplitude steps of 0.1 x ``amplitude_over_pitch`` x pitch (growing), until that force
   changes sign, i.e. the buckled equilibrium has been passed; plain Newton then converges
   on it. The sign is the one for which the bottom-left hole elongates along its
   imperfection's major axis (the paper's 0.14 % ellipse picks the sign, not the
   occurrence). The switch is accepted when the new equilibrium has fewer negative
   eigenvalues.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from smpvisco.core.options import options_from_mapping
from smpvisco.core.schema import schema_defaults
from smpvisco.fe.holes import hole_outlines, polygon_moments
from smpvisco.fe.newton import Factorization, NewtonResult, SolverOptions, newton


@dataclass(frozen=True)
@schema_defaults("membrane", "/$defs/membrane/properties/buckling")
class BucklingOptions:
    monitor: bool
    amplitude_over_pitch: float
    max_switches: int
    antisymmetry_max: float  # modes more antisymmetric through the thickness are spurious
    n_modes: int

    @classmethod
    def from_dict(cls, d: dict | None) -> BucklingOptions:
        return options_from_mapping(cls, d, "buckling options")


@dataclass(frozen=True)
class Mode:
    eigenvalue: float
    vector: np.ndarray  # reduced
    antisymmetry: float


def lowest_modes(K, n_modes: int = 3, shift_scale: float | None = None):
    """Lowest eigenpairs of sym(K) by shift-invert with a shift below the lowest eigenvalue.

    The shift starts at -1e-3 x the median diagonal entry and is doubled in magnitude until
    K - sigma I has no negative pivot; staying just below the spectrum keeps Lanczos fast.
    The Lanczos start vector is seeded, so the same K gives the same modes bit for bit.
    """
    Ks = (0.5 * (K + K.T)).tocsc()
    n = Ks.shape[0]
    if shift_scale is None:
        shift_scale = 1e-3 * float(np.median(np.abs(Ks.diagonal())))
    sigma = -shift_scale
    eye = sp.identity(n, format="csc")
    for _ in range(40):
        f = Factorization((Ks - sigma * eye).tocsc(), "MMD_AT_PLUS_A", True)
        if f.negative_pivots == 0:
            break
        sigma *= 2.0
    else:
        raise RuntimeError("could not find a shift below the lowest eigenvalue")
    op = spla.LinearOperator((n, n), matvec=f.solve, dtype=float)
    k = min(n_modes, n - 2)
    # ARPACK's own start vector is random and changes from call to call, which makes a
    # branch switch (and everything after it) differ between runs in the last digits; a
    # seeded random start (not a constant vector, which can be orthogonal to the
    # antisymmetric alternating mode) keeps runs reproducible.
    v0 = np.random.default_rng(0).standard_normal(n)
    try:
        vals, vecs = spla.eigsh(
            Ks,
            k=k,
            sigma=sigma,
            which="LM",
            OPinv=op,
            v0=v0,
            tol=1e-10,
            ncv=min(n - 1, max(2 * k + 1, 20)),
            maxiter=2000,
        )
    except spla.ArpackNoConvergence as exc:  # keep what converged
        vals, vecs = exc.eigenvalues, exc.eigenvectors
    order = np.argsort(vals)
    return vals[order], vecs[:, order]


def through_thickness_antisymmetry(problem, vector: np.ndarray) -> float:
    """||phi_top - phi_bottom|| / ||phi_top + phi_bottom|| of the in-plane hole-wall motion."""
    phi = problem.displacement(vector, np.zeros((problem.cell.n_nodes, 3)))
    nodes = problem.cell.hole_nodes
    top, bottom = phi[nodes[:, -1], :2], phi[nodes[:, 0], :2]
    return float(np.linalg.norm(top - bottom) / max(np.linalg.norm(top + bottom), 1e-300))


def unstable_modes(problem, K, n_modes: int = 3) -> list[Mode]:
    t0 = time.perf_counter()
    vals, vecs = lowest_modes(K, n_modes)
    problem.timers.eigen += time.perf_counter() - t0
    return [
        Mode(float(v), vecs[:, i], through_thickness_antisymmetry(problem, vecs[:, i]))
        for i, v in enumerate(vals)
        if v < 0
    ]


def imperfection_sign(problem, a: np.ndarray, prescribed: np.ndarray, vector: np.ndarray) -> float:
    """+1 or -1: the sign of the mode that elongates hole 0 along its imperfection axis."""
    g = problem.cell.geometry
    phi = np.deg2rad(g.ellipse_angle_deg)
    n = np.array([np.cos(phi), np.sin(phi)])
    m = np.array([-np.sin(phi), np.cos(phi)])
    base = problem.displacement(a, prescribed)
    dphi = problem.displacement(vector, np.zeros_like(prescribed))
    eps = 1e-3 * g.pitch / max(np.abs(dphi).max(), 1e-300)

    def elongation(u):
        _, _, M = polygon_moments(hole_outlines(problem.cell, u)[0])
        return n @ M @ n - m @ M @ m

    return 1.0 if elongation(base + eps * dphi) >= elongation(base - eps * dphi) else -1.0


@dataclass(frozen=True)
class BranchStart:
    """The unstable equilibrium a branch switch starts from and the step it belongs to."""

    a: np.ndarray  # reduced unknowns of the equilibrium
    prescribed: np.ndarray  # prescribed nodal values of the step
    state_n: object  # material state at the start of the step
    dt_reduced: float
    f_ext: np.ndarray | None = None


def switch_branch(
    problem, start: BranchStart, mode: Mode, options: BucklingOptions, solver: SolverOptions
) -> NewtonResult:
    """Follow ``mode`` from the unstable equilibrium ``start.a`` to the buckled one.

    Amplitude control (a bordered Newton system): with psi the mode scaled to unit largest
    in-plane nodal displacement, solve

        r(x) + mu psi = 0,    psi . (x - a) / (psi . psi) = eta,

    for growing amplitude eta. mu is the generalised force that holds the amplitude; it
    vanishes at eta = 0 (the symmetric state) and again on the buckled branch. Once mu
    changes sign the constraint is dropped and plain Newton (with a backtracking line
    search as fallback) converges onto the buckled equilibrium. Directly adding the mode at
    a fixed amplitude (1.5 % of the pitch) fails here: the nearly incompressible material
    turns the second-order volume change of the perturbation into huge pressures, and
    Newton does not recover from that start.

    Parameters
    ----------
    problem
        The membrane problem of the step.
    start
        The unstable equilibrium and its step (prescribed values, material state at the
        start of the step, reduced-time increment, external load).
    mode
        The unstable mode to follow (``unstable_modes``).
    options, solver
        Buckling and Newton options.

    Returns
    -------
    NewtonResult
        Converged on the buckled equilibrium, or not converged with ``start.a``; its
        iteration count includes the amplitude-control iterations.
    """
    a, prescribed = start.a, start.prescribed
    dphi = problem.displacement(mode.vector, np.zeros_like(prescribed))
    psi = mode.vector / np.abs(dphi[:, :2]).max()
    psi = psi * imperfection_sign(problem, a, prescribed, mode.vector)
    x, iterations, failure = _amplitude_control(problem, start, psi, options, solver)
    if failure:
        return NewtonResult(False, a, None, iterations, message=failure)
    args = (prescribed, start.state_n, start.dt_reduced)
    res = newton(problem, x, *args, f_ext=start.f_ext, options=solver)
    if not res.converged:
        ls = SolverOptions(**{**solver.__dict__, "line_search": True, "max_iterations": 40})
        res = newton(problem, x, *args, f_ext=start.f_ext, options=ls)
    res.iterations += iterations
    return res


def _amplitude_control(problem, start: BranchStart, psi, options, solver):
    """Grow the amplitude along ``psi`` until the holding force mu changes sign; returns
    (x, iterations, failure message or "")."""
    g = problem.cell.geometry
    eta_max = options.amplitude_over_pitch * g.pitch * 20.0
    d_eta = options.amplitude_over_pitch * g.pitch * 0.1
    x, mu, eta = start.a.copy(), 0.0, 0.0
    mu_first = None
    iterations = 0
    while eta < eta_max:
        eta_try = eta + d_eta
        xt, mut, its, ok = _bordered_newton(
            problem, start, psi, x + d_eta * psi, mu, eta=eta_try, solver=solver
        )
        iterations += its
        if not ok:
            d_eta *= 0.5
            if d_eta < 1e-6 * g.pitch:
                return start.a, iterations, "amplitude control failed"
            continue
        x, mu, eta = xt, mut, eta_try
        if mu_first is None:
            mu_first = mu
        if mu_first != 0.0 and mu * mu_first < 0.0:
            return x, iterations, ""
        d_eta *= 1.5
    return start.a, iterations, "no buckled equilibrium found"


def _bordered_newton(problem, start: BranchStart, psi, xt, mut, *, eta, solver):
    """Newton on r(x) + mu psi = 0, psi . (x - a) / (psi . psi) = eta from (xt, mut);
    returns (x, mu, iterations, converged)."""
    psi_sq = float(psi @ psi)
    timers = problem.timers
    iterations = 0
    for _ in range(solver.max_iterations):
        ev = problem.evaluate(xt, start.prescribed, start.state_n, start.dt_reduced, start.f_ext)
        if not ev.ok:
            break
        R = ev.r + mut * psi
        c = psi @ (xt - start.a) / psi_sq - eta
        if np.linalg.norm(R) <= max(solver.rtol * ev.force_scale, 1e-14) and abs(c) < 1e-12:
            return xt, mut, iterations, True
        t0 = time.perf_counter()
        lu = Factorization(ev.K, solver.permc_spec, solver.symmetric_mode)
        x1 = lu.solve(-R)
        x2 = lu.solve(psi)
        timers.solve += time.perf_counter() - t0
        iterations += 1
        dmu = (psi @ x1 / psi_sq + c) / (psi @ x2 / psi_sq)
        xt = xt + x1 - dmu * x2
        mut += dmu
    return xt, mut, iterations, False
