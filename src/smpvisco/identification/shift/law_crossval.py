"""Model-form error of the shift law: leave-one-isotherm-out cross-validation, the spread
between the laws, and the misfit factor of the chain.

The reported factor std is the point noise propagated through the pair fits; a law fitted
to the factors has a residual of its own when it cannot follow them (a smooth law through
the kink of a thermoset's factors at T_g). That residual is no noise of the factors and no
band of the fitted law's parameters holds it. It is measured here, per law, without a truth:

- Leave-one-out (:func:`loo_errors`). For each isotherm i (except the reference, whose
  factor 0 the WLF, Arrhenius and piecewise laws reproduce by construction), the law is
  fitted to the other factors and predicts log10 a(T_i); e_i = log10 a_i - prediction.
  ``loo_rms`` = sqrt(mean e_i^2) holds the noise of the factors and the law's failure to
  follow them; the model-form sigma s is the part beyond the noise: the s >= 0 at which
  the errors in units of their noise and s have unit mean square,
  mean(e_i^2 / (v_i + s^2)) = 1 (0 where they already have it at s = 0), the
  excess-dispersion estimate of Paule and Mandel. With one noise variance v for every
  factor this is s^2 = mean e_i^2 - v; the factors' std spans decades (a factor on the
  rubbery plateau is barely determined), and the difference of the unweighted means would
  let that factor's noise pass as model form. For an exact law s is near 0; for a law that
  cannot follow the data it is about its misfit.
- The noise of a leave-one-out error (:func:`loo_noise_variance`). v_i is the variance
  e_i has from the factors' noise alone, diag(M C M^T), C the factors' covariance and
  e = M y the errors as a linear map of the factors (the n - 1 point fit's own variance
  included). Chained factors are sums of the neighbour shifts, so neighbours share most of
  their noise and a left-out factor moves with the law through its neighbours: v_i is
  below std_i^2, by up to half on the virtual specimens. Without a covariance (given
  factors, or a caller that has none) v_i = std_i^2, which overstates the noise.
- Choice among laws (:func:`choice_spread`). The laws within ``CHOICE_WINDOW_AICC`` of the
  lowest AICc (non-degenerate; the table, which reproduces the factors, excluded) are
  weighted by their Akaike weights w_l = exp(-dAICc_l / 2) / sum; the spread about the
  selected law is sqrt(sum_l w_l (f_l(T) - f_sel(T))^2) at each factor's temperature.
- Misfit of the chain (:func:`birge_factor`): sqrt(max(1, chi2_red)) of the neighbour
  pairs (Birge's ratio). The factors' std already carries the chi^2 scale (the pair
  covariance is multiplied by chi2_red); the factor says how far the overlap residuals
  exceed the noise model, which a bootstrap of the point noise alone does not reproduce.

The law's total sigma at T is sqrt(model_form^2 + choice(T)^2), combined in quadrature with
the noise band of the factors (:func:`model_form_record`).

References
----------
Paule, R. C. and Mandel, J. (1982). Consensus values and weighting factors. Journal of
Research of the National Bureau of Standards 87, 377-385.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.shift.laws import (
    fit_arrhenius_shift,
    fit_polynomial_shift,
    fit_wlf_shift,
)
from smpvisco.identification.shift.laws_tg import fit_piecewise_shift
from smpvisco.identification.shift.pairs import fit_sigma

# Laws cross-validated (the table interpolates the factors themselves: its leave-one-out
# error is an interpolation error, not a law's)
CROSS_VALIDATED_LAWS = ("polynomial", "wlf", "arrhenius", "piecewise")
# Laws farther than this from the lowest AICc have essentially no support (Burnham &
# Anderson: > 10) and do not enter the spread between laws.
CHOICE_WINDOW_AICC = 10.0
# A factor within this of T_ref is the reference (its factor is 0 by construction).
REFERENCE_TOLERANCE_C = 0.5
# Step of the hat matrix's differences (decades): far below the factors' noise, far above
# the nonlinear fits' tolerance
HAT_STEP = 1e-4
# 1 - h_ii below this: the factor alone fixes a parameter, its leave-one-out error has no
# noise variance to speak of
LEVERAGE_FLOOR = 1e-9


# the record's own statement of how it was made
RECORD_HOW = (
    "leave-one-isotherm-out prediction errors of each law; model-form sigma = s >= 0 of "
    "mean(e^2 / (v + s^2)) = 1 (Paule-Mandel), v = the error's variance from the factors' "
    "covariance (or std^2 without one); choice sigma = Akaike-weighted spread about the "
    f"selected law of the laws within {CHOICE_WINDOW_AICC:g} AICc; law sigma = their "
    "quadrature sum; birge_factor = sqrt(max(1, chain chi2_red))"
)


def birge_factor(chi2_reduced) -> float:
    """sqrt(max(1, chi2_red)); 1 when the chi^2 is not finite."""
    chi2 = float(chi2_reduced) if chi2_reduced is not None else float("nan")
    return math.sqrt(max(1.0, chi2)) if math.isfinite(chi2) else 1.0


def fit_law(name: str, T, log10a, weights, *, T_ref: float, order: int = 3, T_g=None):
    """The :class:`~smpvisco.identification.shift.laws.ShiftFit` of one law by name
    (ValueError when it cannot be fitted to these factors)."""
    if name == "polynomial":
        return fit_polynomial_shift(T, log10a, weights, min(int(order), len(T) - 1))
    if name == "wlf":
        return fit_wlf_shift(T, log10a, weights, T_ref)
    if name == "arrhenius":
        return fit_arrhenius_shift(T, log10a, weights, T_ref)
    if name == "piecewise":
        return fit_piecewise_shift(T, log10a, weights, T_ref=T_ref, T_g=T_g)
    raise ValueError(f"no cross-validation for the {name!r} law")


def loo_errors(name: str, T, log10a, weights, *, T_ref: float, order: int = 3, T_g=None):
    """Leave-one-out prediction errors log10 a_i - f_(-i)(T_i) of one law (module docstring).

    Parameters
    ----------
    name : str
        A law of ``CROSS_VALIDATED_LAWS``.
    T, log10a, weights : array_like
        Temperatures (degC), factors (decades), 1/sigma per factor.
    T_ref : float
        Reference temperature (degC).
    order : int
        The polynomial's order.
    T_g : float, optional
        The piecewise law's given T_g (None: fitted in each fold).

    Returns
    -------
    ndarray
        One error per factor; NaN at the reference and where the law cannot be fitted
        without that factor.
    """
    T = np.asarray(T, dtype=float)
    y = np.asarray(log10a, dtype=float)
    w = np.asarray(weights, dtype=float)
    errors = np.full(T.size, np.nan)
    for i in range(T.size):
        if abs(T[i] - T_ref) <= REFERENCE_TOLERANCE_C:
            continue
        keep = np.arange(T.size) != i
        try:
            fit = fit_law(name, T[keep], y[keep], w[keep], T_ref=T_ref, order=order, T_g=T_g)
        except ValueError:
            continue
        errors[i] = y[i] - float(fit.function.log10a(T[i]))
    return errors


def model_form_sigma(errors, std, noise_variance=None) -> tuple[float, float, float]:
    """(loo_rms, noise_rms, model_form_sigma) of the finite errors: sqrt(mean e^2),
    sqrt(mean v) over the same factors, and the s >= 0 of mean(e^2 / (v + s^2)) = 1
    (module docstring). v is ``noise_variance`` (:func:`loo_noise_variance`; an error
    whose v is not finite is left out) or, without it, std^2 (a missing std counts 0)."""
    errors = np.asarray(errors, dtype=float)
    if noise_variance is None:
        std = np.asarray(std, dtype=float)
        variance = np.where(np.isfinite(std), std, 0.0) ** 2
        use = np.isfinite(errors)
    else:
        variance = np.asarray(noise_variance, dtype=float)
        use = np.isfinite(errors) & np.isfinite(variance)
    if not np.any(use):
        return float("nan"), float("nan"), float("nan")
    e2 = errors[use] ** 2
    v = variance[use]
    loo = float(np.sqrt(np.mean(e2)))
    return loo, float(np.sqrt(np.mean(v))), excess_dispersion(e2, v)


def loo_noise_variance(
    name: str, T, log10a, weights, covariance, *, T_ref: float, order: int = 3, T_g=None
) -> np.ndarray:
    """Variance of each leave-one-out error from the factors' noise alone (module docstring).

    The errors are e = M y with M = diag(1 / (1 - h_ii)) (I - H), H = d fitted / d y the
    hat matrix of the law's fit to all the factors (weighted least squares: the
    leave-one-out residual is the residual over 1 - h_ii), so their noise covariance is
    M C M^T. H is taken by differences of ``HAT_STEP`` decades per factor: exact for the
    laws linear in their parameters (polynomial, Arrhenius), to first order for WLF and the
    piecewise law.

    Parameters
    ----------
    name : str
        A law of ``CROSS_VALIDATED_LAWS``.
    T, log10a, weights : array_like
        As :func:`loo_errors`.
    covariance : array_like
        The factors' covariance (n x n).
    T_ref, order, T_g
        As :func:`loo_errors`.

    Returns
    -------
    ndarray
        v_i per factor; NaN where the law cannot be fitted or 1 - h_ii is not positive
        (a factor that alone fixes a parameter).
    """
    T = np.asarray(T, dtype=float)
    y = np.asarray(log10a, dtype=float)
    w = np.asarray(weights, dtype=float)
    C = np.asarray(covariance, dtype=float)
    options = {"T_ref": T_ref, "order": order, "T_g": T_g}
    try:
        fitted = np.asarray(fit_law(name, T, y, w, **options).function.log10a(T), dtype=float)
        hat = np.empty((T.size, T.size))
        for j in range(T.size):
            moved = y.copy()
            moved[j] += HAT_STEP
            refit = fit_law(name, T, moved, w, **options).function.log10a(T)
            hat[:, j] = (np.asarray(refit, dtype=float) - fitted) / HAT_STEP
    except ValueError:
        return np.full(T.size, np.nan)
    leverage = 1.0 - np.diag(hat)
    positive = leverage > LEVERAGE_FLOOR
    M = (np.eye(T.size) - hat) / np.where(positive, leverage, np.nan)[:, None]
    return np.where(positive, np.einsum("ij,jk,ik->i", M, C, M), np.nan)


def excess_dispersion(e2, v) -> float:
    """sqrt(t) of mean(e2 / (v + t)) = 1, t >= 0 (0 when the mean at t = 0 is at most 1).

    The mean decreases in t, and at t = mean(e2) it is at most 1 (at most 1/2 at twice
    that, which rounding cannot move across 1), so the root is bracketed by
    [0, 2 mean(e2)]; an error of zero with a variance of zero counts 0.
    """
    e2 = np.asarray(e2, dtype=float)
    v = np.asarray(v, dtype=float)

    def excess(t: float) -> float:
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(e2 > 0, e2 / (v + t), 0.0)
        return float(np.mean(ratio)) - 1.0

    upper = 2.0 * float(np.mean(e2))
    if upper == 0.0 or excess(0.0) <= 0.0:
        return 0.0
    # t > 0 where some v is 0: the root lies above the smallest positive scale there is
    lower = upper * 1e-30
    if excess(lower) <= 0.0:
        return math.sqrt(lower)
    return math.sqrt(brentq(excess, lower, upper, xtol=upper * 1e-14, rtol=1e-12))


def akaike_weights(candidates: dict, window: float = CHOICE_WINDOW_AICC) -> dict:
    """Akaike weights of the candidates (law -> AICc) within ``window`` of the lowest."""
    finite = {k: float(v) for k, v in candidates.items() if v is not None and math.isfinite(v)}
    if not finite:
        return {}
    lowest = min(finite.values())
    raw = {k: math.exp(-(v - lowest) / 2) for k, v in finite.items() if v - lowest <= window}
    total = sum(raw.values())
    return {k: v / total for k, v in raw.items()}


def choice_spread(functions: dict, weights: dict, selected: str, T) -> np.ndarray:
    """sqrt(sum_l w_l (f_l(T) - f_selected(T))^2) at the temperatures ``T``."""
    T = np.asarray(T, dtype=float)
    base = np.asarray(functions[selected].log10a(T), dtype=float)
    total = np.zeros(T.size)
    for name, weight in weights.items():
        total += weight * (np.asarray(functions[name].log10a(T), dtype=float) - base) ** 2
    return np.sqrt(total)


def _weighted_laws(shift_fit: dict) -> tuple[dict, dict]:
    """The Akaike weights of the laws within the window (the table and degenerate fits
    left out) and the shift functions of those laws and of the selected one."""
    selection = shift_fit.get("selection") or {}
    degenerate = selection.get("degenerate") or {}
    candidates = {
        name: (entry or {}).get("aicc")
        for name, entry in (selection.get("candidates") or {}).items()
        if name != "table" and name not in degenerate
    }
    weights = akaike_weights(candidates)
    functions = {
        name: ShiftFunction.from_dict(shift_fit[name])
        for name in {*weights, shift_fit["selected"]}
        if shift_fit.get(name) is not None
    }
    return {k: v for k, v in weights.items() if k in functions}, functions


def law_record(name: str, T, y, std, weights, covariance, **options) -> dict:
    """One law's entry of :func:`model_form_record`: its leave-one-out errors, their noise
    (:func:`loo_noise_variance` with a covariance, None without), ``loo_rms``,
    ``noise_rms`` and ``model_form_sigma`` (:func:`model_form_sigma`). ``options``:
    ``T_ref``, ``order``, ``T_g`` as for :func:`loo_errors`."""
    errors = loo_errors(name, T, y, weights, **options)
    variance = None
    if covariance is not None:
        variance = loo_noise_variance(name, T, y, weights, covariance, **options)
    loo, noise, sigma = model_form_sigma(errors, std, variance)
    noise_std = None
    if variance is not None:
        noise_std = [
            math.sqrt(max(v, 0.0)) if math.isfinite(v) and math.isfinite(e) else None
            for v, e in zip(variance, errors, strict=True)
        ]
    return {
        "loo_errors": [None if not math.isfinite(e) else float(e) for e in errors],
        "loo_noise_std": noise_std,
        "loo_rms": loo,
        "noise_rms": noise,
        "model_form_sigma": sigma,
    }


def model_form_record(
    factors,
    shift_fit: dict,
    chain_chi2_reduced,
    *,
    order: int = 3,
    T_g=None,
    laws=None,
    covariance=None,
):
    """The ``model_form`` block of ``shift_fit.json`` (module docstring).

    Parameters
    ----------
    factors : DataFrame
        ``temperature_C, log10_aT, log10_aT_std`` (a missing std: uniform weights, the
        noise part counted 0).
    shift_fit : dict
        ``shift_fit.json`` content (its ``T_ref``, ``selected``, laws and ``selection``).
    chain_chi2_reduced : float or None
        The pairs' reduced chi^2 (None: the factors were given).
    order : int
        The polynomial's order.
    T_g : float, optional
        The piecewise law's given T_g.
    laws : iterable of str, optional
        The laws cross-validated (default: those of ``CROSS_VALIDATED_LAWS`` that are
        selected or within the AICc window of the choice; the piecewise law's T_g scan
        makes it the costly one).
    covariance : array_like, optional
        The factors' covariance: the leave-one-out errors' noise is then
        :func:`loo_noise_variance`; without it, each factor's std^2.

    Returns
    -------
    dict
        ``birge_factor``, per law ``loo_errors``, ``loo_rms``, ``noise_rms``,
        ``model_form_sigma``; the selected law's ``model_form_sigma`` and ``choice_sigma``
        per factor, ``law_sigma`` = their quadrature sum, ``akaike_weights`` and how.
    """
    T = factors["temperature_C"].to_numpy(dtype=float)
    y = factors["log10_aT"].to_numpy(dtype=float)
    std = factors["log10_aT_std"].to_numpy(dtype=float)
    weights = 1.0 / fit_sigma(std) if np.all(np.isfinite(std)) else np.ones(T.size)
    T_ref = float(shift_fit["T_ref"])
    selected = shift_fit["selected"]
    weights_aicc, functions = _weighted_laws(shift_fit)
    if laws is None:
        # only the selected law's sigma enters the bands: the laws outside the AICc window
        # are not cross-validated (the piecewise law's T_g scan per fold costs seconds)
        names = tuple(n for n in CROSS_VALIDATED_LAWS if n == selected or n in weights_aicc)
    else:
        names = tuple(laws)
    options = {"T_ref": T_ref, "order": order, "T_g": T_g}
    laws = {
        name: law_record(name, T, y, std, weights, covariance, **options)
        for name in names
        if shift_fit.get(name) is not None
    }
    choice = choice_spread(functions, weights_aicc, selected, T)
    own = (laws.get(selected) or {}).get("model_form_sigma")
    own = 0.0 if own is None or not math.isfinite(own) else own
    law_sigma = np.sqrt(own**2 + choice**2)
    noise = float(np.sqrt(np.nanmean(std**2))) if np.any(np.isfinite(std)) else float("nan")
    return {
        "birge_factor": birge_factor(chain_chi2_reduced),
        "chain_chi2_reduced": chain_chi2_reduced,
        "laws": laws,
        "selected": selected,
        "selected_model_form_sigma": own,
        "akaike_weights": weights_aicc,
        "temperature_C": T.tolist(),
        "choice_sigma": choice.tolist(),
        "law_sigma": law_sigma.tolist(),
        "factor_noise_rms": noise,
        "model_form_dominates": bool(
            math.isfinite(noise) and float(np.sqrt(np.mean(law_sigma**2))) > noise
        ),
        "how": RECORD_HOW,
    }


def model_form_metrics(record: dict) -> dict:
    """Flat metrics of :func:`model_form_record`."""
    selected = record["laws"].get(record["selected"]) or {}
    return {
        "birge_factor": record["birge_factor"],
        "shift_law_loo_rms": selected.get("loo_rms"),
        "shift_law_model_form_sigma": record["selected_model_form_sigma"],
        "shift_law_choice_sigma_max": max(record["choice_sigma"], default=0.0),
        "shift_law_sigma_rms": float(np.sqrt(np.mean(np.square(record["law_sigma"])))),
        "shift_factor_noise_rms": record["factor_noise_rms"],
        "shift_law_model_form_dominates": record["model_form_dominates"],
    }


def add_model_form(
    shift_fit: dict, metrics: dict, factors, mastercurve: dict, *, covariance=None
) -> dict:
    """``shift_fit["model_form"]`` (:func:`model_form_record`) and its flat metrics added
    to the shift step's outputs, in place; returns the record.

    Parameters
    ----------
    shift_fit, metrics : dict
        The shift step's ``shift_fit.json`` and ``metrics.json`` contents.
    factors : DataFrame
        Its shift factors.
    mastercurve : dict
        The ``mastercurve`` config section (``polynomial_order``, ``T_g``).
    covariance : array_like, optional
        The factors' covariance (:func:`model_form_record`).
    """
    record = model_form_record(
        factors,
        shift_fit,
        metrics.get("chain_chi2_reduced"),
        order=int(mastercurve.get("polynomial_order", 3)),
        T_g=mastercurve.get("T_g"),
        covariance=covariance,
    )
    shift_fit["model_form"] = record
    metrics.update(model_form_metrics(record))
    return record


def law_sigma_at(record: dict, shift_fit: dict, T) -> np.ndarray:
    """The law's sigma at temperatures ``T``: the selected law's model-form sigma and the
    Akaike-weighted spread between laws there, in quadrature (:func:`model_form_record`)."""
    weights = record["akaike_weights"]
    functions = {
        name: ShiftFunction.from_dict(shift_fit[name]) for name in {*weights, record["selected"]}
    }
    choice = choice_spread(functions, weights, record["selected"], T)
    return np.hypot(record["selected_model_form_sigma"], choice)
