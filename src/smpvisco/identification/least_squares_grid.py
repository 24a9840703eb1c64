"""Prony moduli by least squares in log space on a fixed tau grid, optionally with free times.

    E(t) = E_eq + sum_i E_i exp(-t / tau_i),   E_eq >= 0, E_i >= 0,

    minimise  sum_j [log10 E(t_j) - log10 E_j]^2

on a fixed log-uniform tau grid (``n_terms`` times from ``tau_max`` down to ``tau_min``,
the same span rule as the staircase, :func:`smpvisco.identification.staircase.tau_bounds`:
t/2 at each end of the master curve, widened by ``margin_decades``). The moduli enter
linearly but the residual is in log space, so the problem is solved by Gauss-Newton with a
non-negativity constraint: at iterate M_k (the current model, M_0 = the data)
log10 E(t) ~ log10 M_k + (E(t) - M_k) / (M_k ln 10), which makes each step one NNLS problem
(:mod:`smpvisco.identification.scaled_nnls`) in the relative residual
``(A x - M_k) / M_k - ln(E_j / M_k)``. It is iterated until the log-space objective stops
falling (usually 3-6 steps). Optionally (:func:`refine_times`) the relaxation times are then
freed too: bounded least squares (``scipy.optimize.least_squares``) in (log10 tau_i,
sqrt E_i), started from the grid solution, keeping the grid span as bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares, nnls

from smpvisco.core.errors import InputError
from smpvisco.identification.decay import decay
from smpvisco.identification.scaled_nnls import RowScaledNNLS
from smpvisco.identification.staircase import relaxation_times, tau_bounds

LN10 = math.log(10.0)
_MAX_GAUSS_NEWTON = 30


@dataclass(frozen=True, eq=False)
class GridFit:
    """One least-squares fit on a fixed tau grid (all N grid terms, zeros included)."""

    tau: np.ndarray  # s, descending
    E: np.ndarray  # MPa, >= 0
    E_eq: float
    rms_log10E: float
    iterations: int


def checked_master_curve(log10_t, log10_E, source):
    log10_t = np.asarray(log10_t, dtype=float)
    log10_E = np.asarray(log10_E, dtype=float)
    if log10_t.shape != log10_E.shape or log10_t.ndim != 1 or log10_t.size < 4:
        raise InputError(source, "need a master curve of at least 4 points (log10 t, log10 E)")
    if not (np.all(np.isfinite(log10_t)) and np.all(np.isfinite(log10_E))):
        raise InputError(source, "master curve holds non-finite values")
    return log10_t, log10_E


def _rms(model, log10_E) -> float:
    d = np.log10(np.maximum(model, 1e-300)) - log10_E
    return float(np.sqrt(np.mean(d**2)))


def fit_on_grid(
    log10_t, log10_E, tau, source="master curve", E_eq=None, *, reduced=True
) -> GridFit:
    """Non-negative E_eq, E_i on the fixed grid ``tau`` minimising the log10 E residuals.

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve (reduced time in s, modulus in MPa), any order.
    tau : array_like
        Relaxation times (s), strictly descending.
    source : str
        Names the input in error messages.
    E_eq : float, optional
        Equilibrium modulus held fixed (None: fitted, >= 0).
    reduced : bool
        Solve each step through the design's QR (:mod:`smpvisco.identification.scaled_nnls`);
        False: by ``scipy.optimize.nnls`` on the full design, for a fit that
        :func:`refine_times` starts from (its stopping tolerances turn round-off in the start
        into differences in the refined card far above round-off).

    Returns
    -------
    GridFit
        Moduli on the grid (zeros kept), E_eq and the RMS of log10 E.
    """
    log10_t, log10_E = checked_master_curve(log10_t, log10_E, source)
    tau = np.asarray(tau, dtype=float)
    if tau.ndim != 1 or tau.size < 1 or np.any(np.diff(tau) >= 0) or np.any(tau <= 0):
        raise ValueError("tau must be positive and strictly descending")
    t = 10.0**log10_t
    A = decay(t[:, None] / tau[None, :])
    if E_eq is None:
        A = np.column_stack([np.ones_like(t), A])
    fixed = 0.0 if E_eq is None else float(E_eq)
    ln_E = log10_E * LN10
    model = 10.0**log10_E
    best_x, best_rms, iterations = None, math.inf, 0
    solve = RowScaledNNLS(A).solve if reduced else _full_nnls(A)
    for iterations in range(1, _MAX_GAUSS_NEWTON + 1):  # noqa: B007 (count is reported)
        rhs = 1.0 + ln_E - np.log(model) - fixed / model
        x = solve(model, rhs)
        candidate = fixed + A @ x
        rms = _rms(candidate, log10_E)
        if not rms < best_rms * (1.0 - 1e-6):
            if rms < best_rms:
                best_x, best_rms = x, rms
            break
        best_x, best_rms = x, rms
        model = np.maximum(candidate, 1e-300)
    if E_eq is not None:
        best_x = np.concatenate([[fixed], best_x])
    return GridFit(tau, best_x[1:], float(best_x[0]), best_rms, iterations)


def _full_nnls(A):
    def solve(weights, b):
        return nnls(A / weights[:, None], b, maxiter=50 * A.shape[1])[0]

    return solve


def refine_times(log10_t, log10_E, grid: GridFit, fixed_E_eq: bool = False) -> GridFit:
    """Free the relaxation times of the nonzero terms of ``grid`` (bounded least squares).

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve.
    grid : GridFit
        The fixed-grid solution the refinement starts from; its span bounds the times.
    fixed_E_eq : bool
        Keep ``grid.E_eq`` (else it is refined with the moduli).

    Returns
    -------
    GridFit
        The refined fit (times re-sorted descending), or ``grid`` if no better.
    """
    keep = grid.E > 0
    log_tau0 = np.log10(grid.tau[keep])
    lo, hi = np.log10(grid.tau[-1]), np.log10(grid.tau[0])
    n = log_tau0.size
    t = 10.0 ** np.asarray(log10_t, dtype=float)
    log10_E = np.asarray(log10_E, dtype=float)

    def unpack(p):
        s0 = math.sqrt(grid.E_eq) if fixed_E_eq else p[n]
        return 10.0 ** p[:n], np.concatenate([[s0], p[n + (0 if fixed_E_eq else 1) :]])

    def model(p):
        tau, s = unpack(p)
        return decay(t[:, None] / tau[None, :]) @ s[1:] ** 2 + s[0] ** 2

    def residual(p):
        return np.log10(np.maximum(model(p), 1e-300)) - log10_E

    def jacobian(p):
        tau, s = unpack(p)
        decays = decay(t[:, None] / tau[None, :])
        J = np.empty((t.size, 2 * n + 1))
        J[:, :n] = decays * (t[:, None] / tau[None, :]) * s[1:] ** 2 * LN10
        J[:, n] = 2.0 * s[0]
        J[:, n + 1 :] = decays * 2.0 * s[1:]
        if fixed_E_eq:
            J = np.delete(J, n, axis=1)
        return J / (np.maximum(model(p), 1e-300) * LN10)[:, None]

    start = [] if fixed_E_eq else [math.sqrt(grid.E_eq)]
    p0 = np.concatenate([log_tau0, start, np.sqrt(grid.E[keep])])
    m = p0.size - n
    lower = np.concatenate([np.full(n, lo), np.full(m, -np.inf)])
    upper = np.concatenate([np.full(n, hi), np.full(m, np.inf)])
    sol = least_squares(
        residual, np.clip(p0, lower, upper), jac=jacobian, bounds=(lower, upper), x_scale="jac"
    )
    rms = float(np.sqrt(np.mean(sol.fun**2)))
    if not rms < grid.rms_log10E:
        return grid
    order = np.argsort(-sol.x[:n])
    if np.any(np.diff(sol.x[:n][order]) >= 0):  # two times merged: keep the grid card
        return grid
    amp = unpack(sol.x)[1] ** 2
    E_eq = grid.E_eq if fixed_E_eq else float(amp[0])
    return GridFit(10.0 ** sol.x[:n][order], amp[1:][order], E_eq, rms, grid.iterations)


def prony_grid(log10_t, n, margin_decades=0.0) -> np.ndarray:
    """N log-uniform relaxation times over the master curve's span (the staircase's rule)."""
    tau_max, tau_min = tau_bounds(log10_t.min(), log10_t.max(), margin_decades)
    return relaxation_times(tau_max, tau_min, n)
