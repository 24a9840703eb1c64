"""Shift laws fitted to shift factors: polynomial, WLF, Arrhenius, and the choice among them.

Convention (:mod:`smpvisco.identification.shift.function`): log10 a(T), T in degC.

Shift-function fits.  log10 a(T) = sum_k c_k T^k (eq. 10 form, T in degC, order from
config) by weighted linear least squares, and WLF log10 a = -C1 (T - T_ref) /
(C2 + T - T_ref) by ``least_squares`` with C2 >= T_ref - T_min + margin, so the
denominator stays positive on the data range.  Weights 1/sigma, sigma^2 = std^2 +
(0.1 median std)^2 (the floor keeps the zero-std reference point finite; the weights use
the std relative to the reference segment, so the re-referencing offset, common to all,
does not enter them).  Arrhenius log10 a = Ea / (R ln 10) (1/T - 1/T_ref) (T in K) is
linear in Ea: weighted linear least squares, exactly 0 at T_ref like WLF.

Choosing the law (``selected_fit='best'``).  Each candidate (polynomial, WLF, Arrhenius)
is scored by the small-sample corrected Akaike criterion on the weighted residuals,
AICc = n ln(WRSS / n) + 2 K + 2 K (K + 1) / (n - K - 1), K = p + 1 (the p parameters of
the law and the common scale of the sigma_i, which ln(WRSS / n) estimates: the reported
sigma are themselves rescaled by a reduced chi^2 and hold no model error of a wrong law),
and among the laws within ``PARSIMONY_AICC`` = 2 of the lowest AICc (equally supported,
Burnham & Anderson's rule of thumb) the one with fewest parameters is selected, the lowest
AICc among those.  Arrhenius is WLF with C2 = T_ref + 273.15 K, so on Arrhenius data WLF
fits as well plus noise; without this rule WLF won by 0.02 AICc on the virtual acrylate
(C2 = 356.8 K for 358.15), and the rule was adopted on seeing that.  AICc rather than
AIC: with n = 10-30 factors and K up to 5, n / K is far below the ~40 above which the
two agree, and plain AIC lets the four-coefficient cubic, which can bend to follow almost
any smooth law, win on noise alone far more often.  Plain AIC = n ln(WRSS / n) + 2 p is
reported beside it.

The records written: :func:`shift_fit_content` (``shift_fit.json``) and
:func:`fit_metrics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from smpvisco.identification.shift.function import GAS_CONSTANT, KELVIN_OFFSET, ShiftFunction

LAWS = ("polynomial", "wlf", "arrhenius", "piecewise", "table")


# Laws within this AICc of the lowest are taken as equally supported by the data
# (Burnham & Anderson's rule of thumb); among them the one with fewest parameters is used.
PARSIMONY_AICC = 2.0


SELECTIONS = (*LAWS, "best")
# A law with a change point needs this AICc lead over every smooth law to be chosen by
# best (Burnham & Anderson: > 10, essentially no support for the other). The scan over T_g
# fits noise better than an ordinary parameter: with the plain margin of 2 the piecewise law
# beat the generating Arrhenius law in 7 of 50 noise draws of tests/test_shift.py; on the
# kinked factors of tests/test_shift_laws_tg.py it leads by far more than 10.
CHANGE_POINT_AICC = 10.0


@dataclass(frozen=True)
class ShiftFit:
    """A fitted shift function with its goodness of fit (residuals in decades)."""

    function: ShiftFunction
    rms_log10a: float  # unweighted RMS residual
    weighted_rms: float  # sqrt(WRSS / n)
    aic: float  # n ln(WRSS / n) + 2 p
    n_points: int
    n_parameters: int
    aicc: float = float("nan")  # the selection criterion (module docstring)
    degenerate: str | None = None  # why the fit is no result (laws_tg.wlf_degeneracy)

    def summary(self) -> dict:
        return {
            "function": self.function.to_dict(),
            "rms_log10a": self.rms_log10a,
            "weighted_rms": self.weighted_rms,
            "aic": self.aic,
            "aicc": self.aicc,
            "n_points": self.n_points,
            "n_parameters": self.n_parameters,
            "degenerate": self.degenerate,
        }


def select_law(fits: dict, selected_fit: str) -> str:
    """The law used: ``selected_fit`` itself, or for ``best`` the fitted law of lowest AICc.

    Parameters
    ----------
    fits : dict
        Law name -> :class:`ShiftFit` or None (the law could not be fitted).
    selected_fit : str
        ``polynomial`` | ``wlf`` | ``arrhenius`` | ``best``.

    Returns
    -------
    str
        The law's name (it may be one that could not be fitted when named explicitly; the
        caller refuses that with the reason).
    """
    if selected_fit != "best":
        return selected_fit
    # a degenerate fit is no result, and the table reproduces the factors themselves
    scored = {
        name: fit
        for name, fit in fits.items()
        if fit is not None and fit.degenerate is None and name != "table"
    }
    finite = {name: fit for name, fit in scored.items() if math.isfinite(fit.aicc)} or scored
    finite = _without_weak_change_point(finite)
    lowest = min(fit.aicc for fit in finite.values())
    supported = [n for n, fit in finite.items() if fit.aicc - lowest < PARSIMONY_AICC]
    return min(supported, key=lambda n: (finite[n].n_parameters, finite[n].aicc))


def _without_weak_change_point(fits: dict) -> dict:
    """The piecewise law stays a candidate of best only with a lead of
    ``CHANGE_POINT_AICC`` over every smooth law (its T_g is a change point)."""
    if "piecewise" not in fits or len(fits) < 2:
        return fits
    others = min(fit.aicc for name, fit in fits.items() if name != "piecewise")
    if fits["piecewise"].aicc < others - CHANGE_POINT_AICC:
        return fits
    return {name: fit for name, fit in fits.items() if name != "piecewise"}


def selection_record(fits: dict, selected_fit: str, chosen: str) -> dict:
    """The ``selection`` block of ``shift_fit.json``: rule, choice and every candidate.

    Parameters
    ----------
    fits : dict
        Law name -> :class:`ShiftFit` or None.
    selected_fit : str
        The configured rule.
    chosen : str
        The law selected.

    Returns
    -------
    dict
        ``rule``, ``criterion``, ``selected`` and per law its ``aicc``, ``aic``,
        ``delta_aicc`` (to the lowest) and ``parameters`` (None: not fitted).
    """
    scores = [f.aicc for f in fits.values() if f is not None and math.isfinite(f.aicc)]
    best = min(scores) if scores else float("nan")
    candidates = {
        name: None
        if fit is None
        else {
            "aicc": fit.aicc,
            "aic": fit.aic,
            "delta_aicc": fit.aicc - best,
            "rms_log10a": fit.rms_log10a,
            "parameters": fit.function.to_dict(),
        }
        for name, fit in fits.items()
    }
    return {
        "rule": selected_fit,
        "criterion": "AICc on the residuals weighted by 1/sigma of each factor",
        "selected": chosen,
        "candidates": candidates,
        "degenerate": {
            name: fit.degenerate for name, fit in fits.items() if fit is not None and fit.degenerate
        },
    }


def fits_record(laws: dict, problems: dict, choice: str, selected_fit: str) -> dict:
    """The ``fits`` block of the shift diagnostics: every law's summary and the choice."""
    return {
        **{name: None if fit is None else fit.summary() for name, fit in laws.items()},
        **{f"{name}_problem": why for name, why in problems.items()},
        "selected": choice,
        "selection_rule": selected_fit,
    }


def shift_fit_content(fits: dict, chosen: str, T_ref: float, selected_fit: str) -> dict:
    """``shift_fit.json``: each law's function (None: not fitted), the choice, the fits.

    Parameters
    ----------
    fits : dict
        Law name -> :class:`ShiftFit` or None.
    chosen : str
        The law selected (:func:`select_law`).
    T_ref : float
        Reference temperature (degC).
    selected_fit : str
        The configured rule.

    Returns
    -------
    dict
    """
    return {
        **{name: None if fit is None else fit.function.to_dict() for name, fit in fits.items()},
        "selected": chosen,
        "T_ref": float(T_ref),
        "fits": {name: None if fit is None else fit.summary() for name, fit in fits.items()},
        "selection": selection_record(fits, selected_fit, chosen),
    }


def fit_metrics(shift_fit: dict) -> dict:
    """Flat metrics of the shift-law fits: the choice, RMS, AIC, AICc and parameters of
    each law (None: not fitted).

    Parameters
    ----------
    shift_fit : dict
        ``shift_fit.json`` content (:func:`shift_fit_content`).

    Returns
    -------
    dict
    """
    out = {"selected": shift_fit["selected"]}
    fits = shift_fit.get("fits") or {}
    for name in LAWS:
        for key in ("rms_log10a", "aic", "aicc"):
            out[f"{name}_{key}"] = (fits.get(name) or {}).get(key)
    wlf, arrhenius = shift_fit.get("wlf") or {}, shift_fit.get("arrhenius") or {}
    out["wlf_C1"], out["wlf_C2"] = wlf.get("C1"), wlf.get("C2")
    out["arrhenius_Ea_kJ_per_mol"] = arrhenius["Ea"] / 1e3 if arrhenius else None
    piecewise = shift_fit.get("piecewise") or {}
    out["piecewise_T_g"] = piecewise.get("T_g")
    out["wlf_degenerate"] = ((shift_fit.get("selection") or {}).get("degenerate") or {}).get("wlf")
    # the cubic's coefficients for every input (the report's Fig. 2 table)
    for k, c in enumerate(((shift_fit.get("polynomial") or {}).get("coefficients") or [])[::-1]):
        out[f"polynomial_c{k}"] = c
    return out


def _shift_fit(function, T, y, w, k) -> ShiftFit:
    """The fit's RMS, weighted RMS, AIC and AICc (module docstring); k law parameters."""
    resid = y - function.log10a(T)
    wrss = float(np.sum((w * resid) ** 2))
    n = T.size
    log_likelihood_term = n * math.log(max(wrss / n, 1e-300))
    aic = log_likelihood_term + 2 * k
    K = k + 1  # with the common scale of sigma
    aicc = log_likelihood_term + 2 * K + (2 * K * (K + 1) / (n - K - 1) if n > K + 1 else math.inf)
    rms = float(np.sqrt(np.mean(resid**2)))
    return ShiftFit(function, rms, math.sqrt(wrss / n), aic, int(n), int(k), aicc)


def _fit_inputs(T, log10a, weights):
    T = np.asarray(T, dtype=float)
    y = np.asarray(log10a, dtype=float)
    w = np.ones_like(T) if weights is None else np.asarray(weights, dtype=float)
    if not (T.shape == y.shape == w.shape and T.ndim == 1):
        raise ValueError("T, log10a and weights must be 1-D arrays of the same length")
    if not (np.all(np.isfinite(T)) and np.all(np.isfinite(y))):
        raise ValueError("T and log10a must be finite")
    if not np.all(np.isfinite(w) & (w > 0)):
        raise ValueError("weights must be finite and positive (they are 1/sigma)")
    return T, y, w


def fit_polynomial_shift(T, log10a, weights=None, order: int = 3) -> ShiftFit:
    """Weighted least-squares polynomial log10 a(T) = sum_k c_k T^k, T in degC (eq. 10).

    ``weights`` are 1/sigma per point (multiplying the residuals, as numpy's ``polyfit``).
    """
    T, y, w = _fit_inputs(T, log10a, weights)
    order = int(order)
    if order < 0 or T.size < order + 1:
        raise ValueError(f"a polynomial of order {order} needs at least {order + 1} points")
    # Fitting on a scaled T keeps the normal equations well conditioned; convert() maps the
    # coefficients back to plain T in degC.
    poly = np.polynomial.Polynomial.fit(T, y, order, w=w).convert()
    coef = np.zeros(order + 1)
    coef[: poly.coef.size] = poly.coef
    return _shift_fit(ShiftFunction.polynomial(coef[::-1]), T, y, w, order + 1)


def fit_wlf_shift(T, log10a, weights=None, T_ref: float = float("nan")) -> ShiftFit:
    """WLF log10 a = -C1 (T - T_ref) / (C2 + T - T_ref) by bounded least squares.

    C2 is kept above T_ref - min(T) (plus a small margin), so the denominator is positive
    on the whole data range; C1 is free.  ``weights`` are 1/sigma per point.
    """
    T, y, w = _fit_inputs(T, log10a, weights)
    if not math.isfinite(T_ref):
        raise ValueError("fit_wlf_shift needs a finite T_ref")
    dT = T - T_ref
    informative = np.abs(dT) > 0
    if np.count_nonzero(informative) < 2:
        raise ValueError("a WLF fit needs at least two points away from T_ref")
    margin = 1e-3 * max(np.ptp(T), 1.0)
    lower = max(T_ref - T.min(), 0.0) + margin

    # Start from the linearised form -(T - T_ref) / log10 a = C2 / C1 + (T - T_ref) / C1.
    use = informative & (dT * y < 0)
    C1 = C2 = float("nan")
    if np.count_nonzero(use) >= 2:
        slope, intercept = np.polyfit(dT[use], -dT[use] / y[use], 1)
        if slope > 0:
            C1, C2 = 1.0 / slope, intercept / slope
    if not (math.isfinite(C1) and C2 > lower):
        C2 = max(2.0 * lower, np.ptp(T))
        g = dT / (C2 + dT)
        C1 = -float(np.sum(w**2 * y * g) / np.sum(w**2 * g * g))

    def residual(p):
        return w * (y + p[0] * dT / (p[1] + dT))

    def jacobian(p):
        denom = p[1] + dT
        return np.column_stack([w * dT / denom, -w * p[0] * dT / denom**2])

    sol = least_squares(
        residual,
        [C1, C2],
        jac=jacobian,
        bounds=([-np.inf, lower], np.inf),
        x_scale="jac",
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
        max_nfev=10000,
    )
    return _shift_fit(ShiftFunction.wlf(sol.x[0], sol.x[1], T_ref), T, y, w, 2)


def fit_arrhenius_shift(T, log10a, weights=None, T_ref: float = float("nan")) -> ShiftFit:
    """Arrhenius log10 a = Ea / (R ln 10) (1/T - 1/T_ref), T in K, by weighted least squares.

    Linear in Ea, so the estimate is closed-form: Ea = sum w^2 y g / sum w^2 g^2 with
    g = (1/T - 1/T_ref) / (R ln 10).  ``weights`` are 1/sigma per point.

    Parameters
    ----------
    T, log10a : array_like
        Temperatures (degC) and shift factors (decades).
    weights : array_like, optional
        1/sigma per point (default 1).
    T_ref : float
        Reference temperature (degC), where log10 a = 0.

    Returns
    -------
    ShiftFit
    """
    T, y, w = _fit_inputs(T, log10a, weights)
    if not (math.isfinite(T_ref) and T_ref > -KELVIN_OFFSET and np.all(T > -KELVIN_OFFSET)):
        raise ValueError("an Arrhenius fit needs a finite T_ref and temperatures above 0 K")
    g = (1.0 / (T + KELVIN_OFFSET) - 1.0 / (T_ref + KELVIN_OFFSET)) / (GAS_CONSTANT * math.log(10))
    if np.count_nonzero(g) < 1:
        raise ValueError("an Arrhenius fit needs a point away from T_ref")
    Ea = float(np.sum(w**2 * y * g) / np.sum(w**2 * g * g))
    return _shift_fit(ShiftFunction.arrhenius(Ea, T_ref), T, y, w, 1)
