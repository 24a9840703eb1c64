"""Shift laws for materials measured across their glass transition, and a degeneracy test.

Two laws beside the polynomial, WLF and Arrhenius of :mod:`smpvisco.identification.shift.function`,
with the same interface (``log10a``, ``dlog10a_dT``, ``a``, ``to_dict``/``from_dict``):

- :class:`PiecewiseLaw`: Arrhenius below a transition temperature T_g, WLF above it, both
  written relative to T_g so that each is 0 there and the law is continuous in log a(T)::

      f(T) = Ea / (R ln 10) (1/T_K - 1/T_g,K)      T < T_g
      f(T) = -C1 (T - T_g) / (C2 + T - T_g)        T >= T_g
      log10 a(T) = f(T) - f(T_ref)

  With C2 > 0 the WLF branch has no singularity above T_g. The slope may jump at T_g (the
  kink of a thermoset's shift factors at its T_g); the value does not.
- :class:`MonotoneTableLaw`: the measured factors themselves, made monotone (non-increasing
  in T) by weighted isotonic regression (pool-adjacent-violators) and interpolated by a
  monotone cubic (PCHIP), linear beyond the measured range with the end slopes. For users
  who need the factors, not a law. It has as many parameters as pooled values, so its AICc
  is infinite once they reach n - 2: the selection ``best`` never picks it; it is chosen by
  name.

Fits (:func:`fit_piecewise_shift`, :func:`fit_table_shift`) take factors and weights 1/sigma
like those of :mod:`smpvisco.identification.shift.laws` and return its ``ShiftFit``. The piecewise
fit profiles T_g: for each T_g on a grid (the data temperatures and the midpoints between
them) Ea, C1, C2 are fitted by bounded least squares, each solve started from the previous
grid point's solution, then the best grid cell is refined by a bounded scalar search of
that profile; a given T_g skips the profile.

Degeneracy (:func:`wlf_degeneracy`). WLF with C2 far beyond the data's temperature span is a
straight line in T on the data: C1 and C2 grow together along the ridge C1/C2 = slope and
neither is determined. Such a fit is flagged when C2 exceeds ``DEGENERATE_C2_SPANS`` spans of
the data, or when the relative standard error of C1 or C2 (from the weighted Jacobian at the
solution, scaled by the reduced chi^2) exceeds ``DEGENERATE_RELATIVE_STD``. Degenerate fits
are reported as such and kept out of ``best``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares, minimize_scalar

from smpvisco.identification.shift.function_tg import (
    GAS_CONSTANT,
    KELVIN_OFFSET,
    MonotoneTableLaw,
    PiecewiseLaw,
)
from smpvisco.identification.shift.laws import ShiftFit, _fit_inputs, _shift_fit

LN10 = math.log(10.0)
# C2 beyond this many spans of the data's temperatures: on the data the WLF is a straight
# line to within span/C2 = 10 % of its curvature term, and C1, C2 are not separately set.
DEGENERATE_C2_SPANS = 10.0
# A parameter whose standard error exceeds its value is not determined by the data.
DEGENERATE_RELATIVE_STD = 1.0
# Parameters of the piecewise law with T_g fitted: Ea, C1, C2, T_g.
FITTED_TG_PARAMETERS = 4
# Temperatures a fitted T_g leaves on each side at least (itself counted on both)
MIN_BELOW, MIN_ABOVE = 3, 4
# Universal WLF constants (Williams, Landel & Ferry 1955): the start of the WLF branch.
_WLF_START = (17.44, 51.6)


# --------------------------------------------------------------------------- fits


def _piecewise_at(T, y, w, T_ref, T_g, start):
    """Ea, C1, C2 by bounded least squares at a fixed T_g: (solution, weighted RSS)."""
    TK = T + KELVIN_OFFSET
    below = T < T_g
    g_below = (1.0 / TK - 1.0 / (T_g + KELVIN_OFFSET)) / (GAS_CONSTANT * LN10)
    g_ref = (1.0 / (T_ref + KELVIN_OFFSET) - 1.0 / (T_g + KELVIN_OFFSET)) / (GAS_CONSTANT * LN10)
    dT, dT_ref = np.maximum(T - T_g, 0.0), max(T_ref - T_g, 0.0)
    ref_below = T_ref < T_g
    scale = np.array([1e5, 10.0, 50.0])  # J/mol, -, K: parameters of order one inside

    def model(p):
        Ea, C1, C2 = p * scale
        f = np.where(below, Ea * g_below, -C1 * dT / (C2 + dT))
        return f - (Ea * g_ref if ref_below else -C1 * dT_ref / (C2 + dT_ref))

    def jacobian(p):
        """d(w (model - y))/dp, analytic (a numerical one costs three model calls more)."""
        _, C1, C2 = p * scale
        J = np.zeros((T.size, 3))
        J[:, 0] = np.where(below, g_below, 0.0) - (g_ref if ref_below else 0.0)
        J[:, 1] = np.where(below, 0.0, -dT / (C2 + dT))
        J[:, 2] = np.where(below, 0.0, C1 * dT / (C2 + dT) ** 2)
        if not ref_below:
            J[:, 1] += dT_ref / (C2 + dT_ref)
            J[:, 2] -= C1 * dT_ref / (C2 + dT_ref) ** 2
        return w[:, None] * J * scale

    sol = least_squares(
        lambda p: w * (model(p) - y),
        np.asarray(start) / scale,
        jac=jacobian,
        bounds=([0.0, 0.0, 1e-6], np.inf),
        xtol=1e-14,
        ftol=1e-14,
        gtol=1e-14,
        max_nfev=2000,
    )
    return sol.x * scale, float(np.sum(sol.fun**2))


def fit_piecewise_shift(T, log10a, weights=None, T_ref=float("nan"), T_g=None) -> ShiftFit:
    """Arrhenius-below / WLF-above law fitted to shift factors (module docstring).

    Parameters
    ----------
    T, log10a : array_like
        Temperatures (degC) and factors (decades).
    weights : array_like, optional
        1/sigma per factor.
    T_ref : float
        Reference temperature (degC): the law is 0 there.
    T_g : float, optional
        The transition temperature (degC), given; None: fitted inside the data range.

    Returns
    -------
    ShiftFit
        With a :class:`PiecewiseLaw`; 3 parameters with T_g given, 4 when fitted.
    """
    T, y, w = _fit_inputs(T, log10a, weights)
    if not math.isfinite(T_ref):
        raise ValueError("fit_piecewise_shift needs a finite T_ref")
    if np.unique(T).size < 4:
        raise ValueError("a piecewise (Arrhenius / WLF) fit needs at least four temperatures")
    start = (1e5, *_WLF_START)
    if T_g is not None:
        T_g = float(T_g)
        params, _ = _piecewise_at(T, y, w, T_ref, T_g, start)
        law = PiecewiseLaw(T_g, *params, T_ref=T_ref)
        return _shift_fit(law, T, y, w, 3)
    levels = np.unique(T)
    # each branch keeps more temperatures than it has parameters plus one (Arrhenius 1,
    # WLF 2): a branch of one or two points would fit noise, not a law
    inner = levels[MIN_BELOW - 1 : levels.size - MIN_ABOVE + 1]
    if inner.size < 2:
        raise ValueError(
            f"a fitted T_g needs {MIN_BELOW + MIN_ABOVE} temperatures at least "
            f"({MIN_BELOW} below it, {MIN_ABOVE} above it)"
        )
    candidates = np.unique(np.concatenate([inner, 0.5 * (inner[1:] + inner[:-1])]))
    best_Tg, params = _profiled_tg(T, y, w, T_ref, candidates, start)
    return _shift_fit(PiecewiseLaw(best_Tg, *params, T_ref=T_ref), T, y, w, FITTED_TG_PARAMETERS)


def _profiled_tg(T, y, w, T_ref, candidates, start):
    """T_g of the smallest weighted RSS and its Ea, C1, C2: the profile on ``candidates``
    (each solve started from the previous candidate's solution, which lies near it: about
    half the model evaluations of starting each from ``start``), then a bounded scalar
    search in the best cell, its solves started from the best candidate's solution."""
    solutions = []
    for Tg in candidates:
        solutions.append(
            _piecewise_at(T, y, w, T_ref, Tg, solutions[-1][0] if solutions else start)
        )
    wrss = np.array([rss for _, rss in solutions])
    k = int(np.argmin(wrss))
    lo, hi = candidates[max(k - 1, 0)], candidates[min(k + 1, candidates.size - 1)]
    best_Tg, params = float(candidates[k]), solutions[k][0]
    if hi > lo:
        search = minimize_scalar(
            lambda Tg: _piecewise_at(T, y, w, T_ref, Tg, solutions[k][0])[1],
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-6},
        )
        if search.fun < wrss[k]:
            best_Tg = float(search.x)
            params, _ = _piecewise_at(T, y, w, T_ref, best_Tg, solutions[k][0])
    return best_Tg, params


def isotonic_decreasing(y, w) -> np.ndarray:
    """Weighted least-squares non-increasing sequence (pool-adjacent-violators)."""
    values, weights, sizes = [], [], []
    for yi, wi in zip(np.asarray(y, float), np.asarray(w, float), strict=True):
        values.append(yi)
        weights.append(wi)
        sizes.append(1)
        while len(values) > 1 and values[-2] < values[-1]:
            wt = weights[-2] + weights[-1]
            v = (values[-2] * weights[-2] + values[-1] * weights[-1]) / wt
            n = sizes[-2] + sizes[-1]
            del values[-1], weights[-1], sizes[-1]
            values[-1], weights[-1], sizes[-1] = v, wt, n
    return np.repeat(values, sizes)


def fit_table_shift(T, log10a, weights=None, T_ref=float("nan")) -> ShiftFit:
    """The measured factors as a monotone table law (module docstring).

    Repeated temperatures are averaged (weights 1/sigma^2), the means made non-increasing by
    isotonic regression, the table shifted so that it is 0 at ``T_ref``.
    """
    T, y, w = _fit_inputs(T, log10a, weights)
    if not math.isfinite(T_ref):
        raise ValueError("fit_table_shift needs a finite T_ref")
    levels, inverse = np.unique(T, return_inverse=True)
    if levels.size < 2:
        raise ValueError("a shift table needs factors at two temperatures at least")
    w2 = np.bincount(inverse, weights=w**2)
    means = np.bincount(inverse, weights=w**2 * y) / w2
    table = isotonic_decreasing(means, w2)
    provisional = MonotoneTableLaw(tuple(levels), tuple(table), T_ref)
    law = MonotoneTableLaw(tuple(levels), tuple(table - provisional._offset), T_ref)
    return _shift_fit(law, T, y, w, int(np.unique(table).size))


# --------------------------------------------------------------------------- degeneracy


def _wlf_parameter_std(C1, C2, T, y, w, T_ref) -> tuple[float, float]:
    dT = T - T_ref
    denom = C2 + dT
    J = np.column_stack([w * dT / denom, -w * C1 * dT / denom**2])
    resid = w * (y + C1 * dT / denom)
    dof = max(T.size - 2, 1)
    chi2_red = float(resid @ resid) / dof
    try:
        cov = np.linalg.inv(J.T @ J) * max(chi2_red, 1e-30)
    except np.linalg.LinAlgError:
        return math.inf, math.inf
    diag = np.diag(cov)
    if np.any(~np.isfinite(diag)) or np.any(diag < 0):
        return math.inf, math.inf
    return float(math.sqrt(diag[0])), float(math.sqrt(diag[1]))


def wlf_degeneracy(function, T, log10a, weights=None) -> str | None:
    """Why a WLF fit is degenerate on these factors, or None (module docstring).

    Parameters
    ----------
    function : ShiftFunction
        A fitted WLF law (other kinds: None).
    T, log10a, weights : array_like
        The factors it was fitted to, with 1/sigma per factor.

    Returns
    -------
    str or None
        One line naming the criterion and the values, or None for a determined fit.
    """
    if getattr(function, "kind", None) != "wlf":
        return None
    T, y, w = _fit_inputs(T, log10a, weights)
    span = float(np.ptp(T))
    C1, C2 = function.C1, function.C2
    if span > 0 and C2 > DEGENERATE_C2_SPANS * span:
        return (
            f"degenerate WLF: C2 = {C2:.3g} K is more than {DEGENERATE_C2_SPANS:g} x the data's "
            f"{span:.3g} K span (a straight line in T; C1/C2 = {C1 / C2:.3g} per K)"
        )
    s1, s2 = _wlf_parameter_std(C1, C2, T, y, w, function.T_ref)
    worst = max(s1 / max(abs(C1), 1e-300), s2 / max(abs(C2), 1e-300))
    if worst > DEGENERATE_RELATIVE_STD:
        return (
            f"degenerate WLF: C1 = {C1:.3g} +- {s1:.2g}, C2 = {C2:.3g} +- {s2:.2g} K "
            "(C1 and C2 not determined separately by the data)"
        )
    return None


# --------------------------------------------------------------------------- selection


def add_tg_laws(fits: dict, problems: dict, T, log10a, weights, *, T_ref, T_g=None) -> None:
    """The piecewise and table laws added to the candidate fits (in place).

    Parameters
    ----------
    fits, problems : dict
        Law name -> ShiftFit (or None) and law name -> why it is None, as
        :func:`smpvisco.identification.shift.candidates.fit_shift_laws` builds them.
    T, log10a, weights : array_like
        The factors (degC, decades, 1/sigma).
    T_ref : float
        Reference temperature (degC).
    T_g : float, optional
        The piecewise law's transition temperature, given (None: fitted).
    """
    for name, fitter, kwargs in (
        ("piecewise", fit_piecewise_shift, {"T_g": T_g}),
        ("table", fit_table_shift, {}),
    ):
        try:
            fits[name] = fitter(T, log10a, weights, T_ref=T_ref, **kwargs)
        except ValueError as exc:
            fits[name], problems[name] = None, str(exc)
