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
them) Ea, C1, C2 >= 0 are fitted by least squares, then the best grid cell is refined by a
bounded scalar search of that profile; a given T_g skips the profile. At a fixed T_g the
law is linear in Ea and C1, so these are projected out (variable projection: a
non-negative pair for each C2) and the weighted RSS is minimised over log C2 alone, by
vectorised scans refined to the vertex of a parabola.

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
from scipy.optimize import minimize_scalar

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
# log C2 (K) scanned by the piecewise fit at each T_g (_piecewise_at): from the lower bound
# 1e-6 K to 1e12 K, where the WLF branch is straight to 1e-10 over any data span
_C2_SCAN = np.linspace(math.log(1e-6), math.log(1e12), 141)
_REFINEMENTS, _REFINE_POINTS = 3, 41


# --------------------------------------------------------------------------- fits


def _nonnegative_pair(A, B, Y):
    """Least-squares Ea, C1 >= 0 of Ea A + C1 B ~ Y and its RSS, for each row of B (the
    last axis runs over the data): the normal equations where their solution is feasible,
    else the better of the two one-variable solutions on the boundary (the problem is a
    convex quadratic; the better one gains more of Y's square, gain = coefficient x its
    column's inner product with Y)."""
    AA, AY = float(A @ A), float(A @ Y)
    AB, BB, BY = B @ A, np.einsum("...i,...i->...", B, B), B @ Y
    det = AA * BB - AB * AB
    with np.errstate(divide="ignore", invalid="ignore"):
        Ea, C1 = (BB * AY - AB * BY) / det, (AA * BY - AB * AY) / det
        inside = (det > 0) & (Ea >= 0) & (C1 >= 0)
    only_a = max(AY, 0.0) / AA if AA > 0 else 0.0
    only_b = np.maximum(BY, 0.0) / np.where(BB > 0, BB, np.inf)
    edge_a = only_a * AY >= only_b * BY
    Ea = np.where(inside, Ea, np.where(edge_a, only_a, 0.0))
    C1 = np.where(inside, C1, np.where(edge_a, 0.0, only_b))
    residual = Ea[..., None] * A + C1[..., None] * B - Y
    return Ea, C1, np.einsum("...i,...i->...", residual, residual)


def _scanned_minimum(f) -> float:
    """The minimiser of f over ``_C2_SCAN``'s range: the scan, ``_REFINEMENTS`` finer scans
    of ``_REFINE_POINTS`` across the best point's two cells of the one before (each one
    vectorised call of f; the last step about 2e-5 in log C2), then the vertex of the
    parabola through the best point and its neighbours, where f is quadratic to that step."""
    grid = _C2_SCAN
    values = f(grid)
    k = int(np.argmin(values))
    for _ in range(_REFINEMENTS):
        grid = np.linspace(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)], _REFINE_POINTS)
        values = f(grid)
        k = int(np.argmin(values))
    if not 0 < k < grid.size - 1:
        return float(grid[k])  # at a bound of the range
    f0, f1, f2 = values[k - 1 : k + 2]
    curvature = f0 - 2.0 * f1 + f2
    step = grid[1] - grid[0]
    return float(grid[k] - 0.5 * step * (f2 - f0) / curvature) if curvature > 0 else float(grid[k])


def _piecewise_at(T, y, w, T_ref, T_g):
    """Ea, C1, C2 >= 0 of least weighted RSS at a fixed T_g: (solution, weighted RSS).

    The model is linear in Ea and C1 (variable projection): for a given C2 they are the
    non-negative least-squares pair of :func:`_nonnegative_pair`, so the RSS is a function
    of C2 alone, minimised over log C2 by a scan of ``_C2_SCAN`` (1e-6 K, the lower bound,
    to 1e12 K) refined by :func:`_scanned_minimum`."""
    kelvin = 1.0 / (T_g + KELVIN_OFFSET)
    g_below = (1.0 / (T + KELVIN_OFFSET) - kelvin) / (GAS_CONSTANT * LN10)
    g_ref = (1.0 / (T_ref + KELVIN_OFFSET) - kelvin) / (GAS_CONSTANT * LN10)
    below, ref_below = T < T_g, T_ref < T_g
    dT, dT_ref = np.maximum(T - T_g, 0.0), max(T_ref - T_g, 0.0)
    A = w * (np.where(below, g_below, 0.0) - (g_ref if ref_below else 0.0))
    Y = w * y

    def wlf_column(C2):
        C2 = np.asarray(C2, dtype=float)[..., None]
        b = np.where(below, 0.0, -dT / (C2 + dT))
        return w * (b if ref_below else b + dT_ref / (C2 + dT_ref))

    def rss(log_C2):
        return _nonnegative_pair(A, wlf_column(np.exp(log_C2)), Y)[2]

    log_C2 = _scanned_minimum(rss)
    Ea, C1, total = _nonnegative_pair(A, wlf_column(math.exp(log_C2)), Y)
    return np.array([float(Ea), float(C1), math.exp(log_C2)]), float(total)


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
    if T_g is not None:
        T_g = float(T_g)
        params, _ = _piecewise_at(T, y, w, T_ref, T_g)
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
    best_Tg, params = _profiled_tg(T, y, w, T_ref, candidates)
    return _shift_fit(PiecewiseLaw(best_Tg, *params, T_ref=T_ref), T, y, w, FITTED_TG_PARAMETERS)


def _profiled_tg(T, y, w, T_ref, candidates):
    """T_g of the smallest weighted RSS and its Ea, C1, C2: the profile on ``candidates``,
    then a bounded scalar search in the best cell."""
    wrss = np.array([_piecewise_at(T, y, w, T_ref, Tg)[1] for Tg in candidates])
    k = int(np.argmin(wrss))
    lo, hi = candidates[max(k - 1, 0)], candidates[min(k + 1, candidates.size - 1)]
    best_Tg = float(candidates[k])
    if hi > lo:
        search = minimize_scalar(
            lambda Tg: _piecewise_at(T, y, w, T_ref, Tg)[1],
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-6},
        )
        if search.fun < wrss[k]:
            best_Tg = float(search.x)
    return best_Tg, _piecewise_at(T, y, w, T_ref, best_Tg)[0]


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
