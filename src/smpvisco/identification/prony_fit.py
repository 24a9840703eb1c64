"""Prony series by least squares on the master curve (beside the paper's staircase).

The staircase (:mod:`smpvisco.identification.prony`, eqs. 8-9) reads its moduli off a
continuous spectrum; its error is that of the spectrum plus the discretisation. This route
fits the series itself to the data::

    E(t) = E_eq + sum_i E_i exp(-t / tau_i),   E_eq >= 0, E_i >= 0,

    minimise  sum_j [log10 E(t_j) - log10 E_j]^2

on a fixed log-uniform tau grid (``n_terms`` times from ``tau_max`` down to ``tau_min``,
the same span rule as the staircase: t/2 at each end of the master curve, widened by
``margin_decades``). The moduli enter linearly but the residual is in log space, so the
problem is solved by Gauss-Newton with a non-negativity constraint: at iterate M_k (the
current model, M_0 = the data) log10 E(t) ~ log10 M_k + (E(t) - M_k) / (M_k ln 10), which
makes each step one NNLS problem (``scipy.optimize.nnls``) in the relative residual
``(A x - M_k) / M_k - ln(E_j / M_k)``. It is iterated until the log-space objective stops
falling (usually 3-6 steps). Optionally (``refine_tau``) the relaxation times are then
freed too: bounded least squares (``scipy.optimize.least_squares``) in (log10 tau_i,
sqrt E_i), started from the grid solution, keeping the grid span as bounds.

Number of terms. ``n_terms`` is an integer or ``"auto"``: then the fit is repeated for
N = ``n_min`` .. ceil(``max_per_decade`` x data span in decades) and N is the smallest
whose RMS log10 E is at most ``target_rms_log10E`` (criterion ``target``), or the one with
the smallest BIC = n ln(RSS/n) + k ln n, k = N + 1 (criterion ``bic``; the master-curve
points of overlapping segments are correlated, so BIC tends to larger N than needed). The
whole curve RMS(N) is returned (:attr:`LeastSquaresProny.rms_curve`) for the report.

E_eq: ``E_eq: rule`` (default) holds it at the staircase's value (``prony.E_eq_rule``, the
paper's smallest measured modulus), so both cards share the equilibrium modulus the
paper's G_eq is defined by; ``E_eq: fitted`` fits it (>= 0) as the long-time limit of the
series, which lies below the last measured modulus when the data still relax there.

Terms with E_i = 0 (NNLS solutions are sparse) are dropped from the card: they change
nothing in E(t). E_glassy = E_eq + sum E_i is the fitted instantaneous modulus, E_neq =
sum E_i, and the shear and bulk moduli follow the staircase's conversions
(:func:`smpvisco.identification.prony.build_series` with the fitted E_i).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares, nnls

from smpvisco.core.errors import InputError
from smpvisco.identification.n_choice import PLATEAU_FRACTION, select_on_noise
from smpvisco.identification.prony import (
    PronySeries,
    card_metrics,
    equilibrium_modulus,
    fit_error,
    relaxation_times,
    tau_bounds,
)
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.superposition import scatter_noise

LN10 = math.log(10.0)
CRITERIA = ("target", "bic", "discrepancy")
ROUTES = ("staircase", "least_squares")
_MAX_GAUSS_NEWTON = 30


@dataclass(frozen=True)
class AutoTerms:
    """How N is chosen when ``n_terms: auto`` (config ``prony.auto``)."""

    criterion: str = "target"
    target_rms_log10E: float = 0.004
    n_min: int = 2
    max_per_decade: float = 2.0

    @classmethod
    def from_mapping(cls, d) -> AutoTerms:
        auto = cls(**(d or {}))
        if auto.criterion not in CRITERIA:
            raise InputError(
                "prony options", f"unknown criterion {auto.criterion!r}", "auto.criterion"
            )
        if not (auto.target_rms_log10E > 0 and auto.n_min >= 1 and auto.max_per_decade > 0):
            raise InputError(
                "prony options",
                "need target_rms_log10E > 0, n_min >= 1 and max_per_decade > 0",
                "auto",
            )
        return auto


@dataclass(frozen=True, eq=False)
class GridFit:
    """One least-squares fit on a fixed tau grid (all N grid terms, zeros included)."""

    tau: np.ndarray  # s, descending
    E: np.ndarray  # MPa, >= 0
    E_eq: float
    rms_log10E: float
    iterations: int


@dataclass(frozen=True, eq=False)
class LeastSquaresProny:
    """The least-squares route's result: the card, the fit and the RMS(N) curve."""

    series: PronySeries
    n_terms_grid: int  # N of the grid (before zero terms were dropped)
    refined: bool
    rms_curve: tuple  # ((N, rms_log10E), ...) for the N tried (one entry if N was fixed)
    criterion: str | None  # "target" | "bic" when N was chosen, else None
    E_eq_fixed: bool = False  # E_eq held at a given value (the E_eq rule), not fitted

    def metrics(self, log10_t, log10_E) -> dict:
        # every term of a least-squares card has E_i > 0 (zero terms are dropped)
        return card_metrics(
            self.series,
            (log10_t, log10_E),
            head={"route": "least_squares"},
            counts={
                "n_terms_requested": self.n_terms_grid,
                "n_terms_criterion": self.criterion,
                "tau_refined": self.refined,
            },
            route={"n_negative_moduli": 0, "negative_moduli_total": 0.0},
        )


def _validated(log10_t, log10_E, source):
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


def fit_on_grid(log10_t, log10_E, tau, source="master curve", E_eq=None) -> GridFit:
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

    Returns
    -------
    GridFit
        Moduli on the grid (zeros kept), E_eq and the RMS of log10 E.
    """
    log10_t, log10_E = _validated(log10_t, log10_E, source)
    tau = np.asarray(tau, dtype=float)
    if tau.ndim != 1 or tau.size < 1 or np.any(np.diff(tau) >= 0) or np.any(tau <= 0):
        raise ValueError("tau must be positive and strictly descending")
    t = 10.0**log10_t
    A = np.exp(-t[:, None] / tau[None, :])
    if E_eq is None:
        A = np.column_stack([np.ones_like(t), A])
    fixed = 0.0 if E_eq is None else float(E_eq)
    ln_E = log10_E * LN10
    model = 10.0**log10_E
    best_x, best_rms, iterations = None, math.inf, 0
    for iterations in range(1, _MAX_GAUSS_NEWTON + 1):  # noqa: B007 (count is reported)
        rhs = 1.0 + ln_E - np.log(model) - fixed / model
        x, _ = nnls(A / model[:, None], rhs, maxiter=50 * A.shape[1])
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
        return np.exp(-t[:, None] / tau[None, :]) @ s[1:] ** 2 + s[0] ** 2

    def residual(p):
        return np.log10(np.maximum(model(p), 1e-300)) - log10_E

    def jacobian(p):
        tau, s = unpack(p)
        decay = np.exp(-t[:, None] / tau[None, :])
        J = np.empty((t.size, 2 * n + 1))
        J[:, :n] = decay * (t[:, None] / tau[None, :]) * s[1:] ** 2 * LN10
        J[:, n] = 2.0 * s[0]
        J[:, n + 1 :] = decay * 2.0 * s[1:]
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


def _grid(log10_t, n, margin_decades):
    tau_max, tau_min = tau_bounds(log10_t.min(), log10_t.max(), margin_decades)
    return relaxation_times(tau_max, tau_min, n)


def choose_n_terms(
    log10_t, log10_E, auto: AutoTerms, margin_decades=0.0, source="master curve", E_eq=None
):
    """N by ``auto.criterion`` and the RMS(N) curve (fixed-grid fits for every N tried).

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve.
    auto : AutoTerms
        Criterion, target and the range of N.
    margin_decades : float
        Widening of the tau span (as the staircase's ``margin_decades``).
    source : str
        Names the input in error messages.
    E_eq : float, optional
        Fixed equilibrium modulus (None: fitted).

    Returns
    -------
    (int, list of (int, float))
        The chosen N and ``[(N, rms_log10E), ...]``.
    """
    log10_t, log10_E = _validated(log10_t, log10_E, source)
    curve, bic = [], []
    for n in n_range(log10_t, auto.max_per_decade, auto.n_min):
        fit = fit_on_grid(log10_t, log10_E, _grid(log10_t, n, margin_decades), source, E_eq)
        curve.append((n, fit.rms_log10E))
        m = log10_E.size
        bic.append(m * math.log(max(fit.rms_log10E**2, 1e-300)) + (n + 1) * math.log(m))
        if auto.criterion == "target" and fit.rms_log10E <= auto.target_rms_log10E:
            return n, curve
    if auto.criterion == "bic":
        return curve[int(np.argmin(bic))][0], curve
    if auto.criterion == "discrepancy":
        noise = scatter_noise(log10_t, log10_E)
        return curve[select_on_noise(curve, noise, "discrepancy", log10_E.size)[0]][0], curve
    return curve[_plateau(curve)][0], curve


def _plateau(curve) -> int:
    """Index of the smallest N within n_choice.PLATEAU_FRACTION of the lowest RMS: where a
    target is out of reach, more terms that no longer improve the fit are not taken."""
    rms = np.array([r for _, r in curve])
    return int(np.argmax(rms <= (1.0 + PLATEAU_FRACTION) * rms.min()))


def material_card(fit, *, shift, T_ref, nu_rubbery, nu_glassy) -> PronySeries:
    """The card of a least-squares fit: nonzero terms, shear and bulk moduli.

    Parameters
    ----------
    fit : GridFit or FrequencyFit
        ``tau`` (descending), ``E``, ``E_eq``.
    shift : ShiftFunction
        The shift function the card carries.
    T_ref : float
        Reference temperature (degC).
    nu_rubbery, nu_glassy : float
        Poisson's ratios for G_eq and the G_i, kappa.

    Returns
    -------
    PronySeries
    """
    keep = np.asarray(fit.E) > 0
    tau, E = np.asarray(fit.tau)[keep], np.asarray(fit.E)[keep]
    return PronySeries(
        T_ref=float(T_ref),
        shift=shift,
        tau=tau,
        E=E,
        G=E / (2.0 * (1.0 + nu_glassy)),
        E_eq=float(fit.E_eq),
        G_eq=float(fit.E_eq / (2.0 * (1.0 + nu_rubbery))),
        E_glassy=float(fit.E_eq + E.sum()),
        E_neq=float(E.sum()),
        kappa=float(E.sum() / (3.0 * (1.0 - 2.0 * nu_glassy))),
        nu_r=float(nu_rubbery),
        nu_g=float(nu_glassy),
    )


def least_squares_prony(
    log10_t,
    log10_E,
    shift: ShiftFunction,
    T_ref: float,
    *,
    n_terms="auto",
    auto=None,
    refine_tau: bool = False,
    margin_decades: float = 0.0,
    E_eq: float | None = None,
    nu_rubbery: float = 0.5,
    nu_glassy: float = 0.35,
    source="master curve",
) -> LeastSquaresProny:
    """The material card by least squares on the master curve (module docstring).

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve at ``T_ref``.
    shift : ShiftFunction
        The shift function the card carries.
    T_ref : float
        Reference temperature (degC).
    n_terms : int or "auto"
        Terms of the tau grid, or chosen by ``auto``.
    auto : mapping or AutoTerms, optional
        The ``prony.auto`` config section.
    refine_tau : bool
        Free the relaxation times after the grid fit.
    margin_decades : float
        Widening of the tau span beyond t/2 of the data at each end.
    E_eq : float, optional
        Equilibrium modulus held fixed (e.g. by the staircase's ``E_eq_rule``); None: fitted.
    nu_rubbery, nu_glassy : float
        Poisson's ratios for G_eq and the G_i, kappa.
    source : str
        Names the input in error messages.

    Returns
    -------
    LeastSquaresProny
    """
    log10_t, log10_E = _validated(log10_t, log10_E, source)
    auto = auto if isinstance(auto, AutoTerms) else AutoTerms.from_mapping(auto)
    criterion = None
    if n_terms == "auto":
        n, curve = choose_n_terms(log10_t, log10_E, auto, margin_decades, source, E_eq)
        criterion = auto.criterion
    elif isinstance(n_terms, int) and not isinstance(n_terms, bool) and n_terms >= 2:
        n, curve = int(n_terms), None
    else:
        raise InputError("prony options", f"n_terms must be >= 2 or 'auto', got {n_terms!r}")
    fit = fit_on_grid(log10_t, log10_E, _grid(log10_t, n, margin_decades), source, E_eq)
    if refine_tau:
        fit = refine_times(log10_t, log10_E, fit, fixed_E_eq=E_eq is not None)
    if curve is None:
        curve = [(n, fit.rms_log10E)]
    keep = fit.E > 0
    if not (fit.E_eq > 0 and np.any(keep)):
        raise InputError(
            source,
            f"least-squares Prony fit gave E_eq = {fit.E_eq:.3g} MPa and "
            f"{np.count_nonzero(keep)} nonzero terms: the master curve does not relax to a "
            "positive equilibrium modulus in the window (check the data's domain and units)",
        )
    series = material_card(
        fit, shift=shift, T_ref=T_ref, nu_rubbery=nu_rubbery, nu_glassy=nu_glassy
    )
    return LeastSquaresProny(
        series, n, bool(refine_tau), tuple(curve), criterion, E_eq_fixed=E_eq is not None
    )


# --- config and the RMS(N) comparison -----------------------------------------------------


def least_squares_from_config(
    log10_t, log10_E, shift, T_ref, *, section: dict, prony: dict, source="master curve", poly=None
) -> LeastSquaresProny:
    """:func:`least_squares_prony` with the ``prony_least_squares`` and ``prony`` sections.

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve.
    shift : ShiftFunction
        The shift function the card carries.
    T_ref : float
        Reference temperature (degC).
    section : dict
        ``prony_least_squares`` (``n_terms``, ``refine_tau``, ``auto``).
    prony : dict
        ``prony`` (Poisson's ratios and ``margin_decades`` are shared with the staircase).
    source : str
        Names the input in error messages.
    poly : LogPolynomial, optional
        For the ``polynomial_at_tmax`` E_eq rule.

    Returns
    -------
    LeastSquaresProny
    """
    E_eq = None
    if section.get("E_eq", "rule") == "rule":
        E_eq = equilibrium_modulus(prony["E_eq_rule"], np.asarray(log10_E, dtype=float), poly)
    return least_squares_prony(
        log10_t,
        log10_E,
        shift,
        T_ref,
        n_terms=section.get("n_terms", "auto"),
        auto=section.get("auto"),
        refine_tau=bool(section.get("refine_tau", False)),
        margin_decades=float(prony.get("margin_decades", 0.0)),
        E_eq=E_eq,
        nu_rubbery=float(prony["nu_rubbery"]),
        nu_glassy=float(prony["nu_glassy"]),
        source=source,
    )


def rms_versus_n(log10_t, log10_E, n_values, staircase=None, margin_decades=0.0, E_eq=None):
    """RMS log10 E of the fixed-grid least-squares fit (and of the staircase) for each N.

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve.
    n_values : iterable of int
        Numbers of terms (>= 2).
    staircase : callable, optional
        ``staircase(n) -> PronySeries`` (the paper's route); NaN where it is refused.
    margin_decades : float
        Widening of the tau span, as for the fits.
    E_eq : float, optional
        Fixed equilibrium modulus of the least-squares fits (None: fitted).

    Returns
    -------
    pandas.DataFrame
        ``n_terms, rms_log10E_least_squares, rms_log10E_staircase``.
    """
    import pandas as pd

    log10_t, log10_E = _validated(log10_t, log10_E, "master curve")
    rows = []
    for n in n_values:
        grid = _grid(log10_t, int(n), margin_decades)
        fit = fit_on_grid(log10_t, log10_E, grid, E_eq=E_eq)
        stair = float("nan")
        if staircase is not None:
            try:
                stair = fit_error(staircase(int(n)), log10_t, log10_E)["rms_log10E"]
            except InputError:
                pass  # the staircase refused this N (negative moduli): no value
        rows.append((int(n), fit.rms_log10E, stair))
    return pd.DataFrame(
        rows, columns=["n_terms", "rms_log10E_least_squares", "rms_log10E_staircase"]
    )


def n_range(log10_t, max_per_decade=2.0, n_min=2) -> range:
    """N = n_min .. ceil(max_per_decade x span of the master curve in decades).

    Parameters
    ----------
    log10_t : array_like
        Reduced times of the master curve.
    max_per_decade : float
        Largest number of terms per decade.
    n_min : int
        Smallest N.

    Returns
    -------
    range
    """
    span = float(np.ptp(np.asarray(log10_t, dtype=float)))
    return range(max(n_min, 2), max(n_min + 1, math.ceil(max_per_decade * span)) + 1)
