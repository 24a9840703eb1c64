"""The shift law's model-form error in the sweep's bands: log10 a(T), E'(T) and tan d(T).

The bootstrap bands of the law (``log10_aT_fit``) carry the noise of the factors it is fitted
to; a law that cannot follow the factors is wrong by more than that. Its model-form sigma
s(T) (leave-one-isotherm-out cross-validation and the spread between laws:
:mod:`smpvisco.identification.shift.law_crossval`, ``shift_fit.json`` ``model_form``) widens
each band at level p, on each side, in quadrature with the band's own half-width h:

    total half-width = sqrt(h^2 + (z_p |dq/dlog10 a| s(T))^2),

z_p the normal quantile of the level, dq/dlog10 a the sensitivity of the quantity to the
law's value at T: 1 for log10 a(T) itself, and for E' and tan d at the sweep's frequency the
card's derivative along the reduced frequency (a shift error moves the reduced frequency by
it). The sweep's temperatures (tan d peak, transition onset and end) sit at a fixed reduced
frequency omega a(T): a law error s there moves them by s / |d log10 a / dT|. h is the total
half-width where the card's errors already widened the band
(:mod:`smpvisco.analysis.uncertainty.total_bands`), the noise half-width otherwise. The
two add in quadrature: the law's error and the card's and noise errors are independent.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import norm

from smpvisco.analysis.uncertainty.replicate_predictions import PredictionGrid
from smpvisco.identification import dma
from smpvisco.identification.shift.law_crossval import law_sigma_at

# decades of reduced frequency of the central difference of E' and tan d
SENSITIVITY_STEP = 0.01


def sensitivities(card, grid: PredictionGrid) -> dict:
    """d quantity / d log10 a(T) on the grid temperatures (module docstring)."""
    omega = 2.0 * np.pi * grid.frequency_hz
    up = dma.dynamic_moduli(
        card, omega * 10**SENSITIVITY_STEP, grid.temperatures_C, grid.cell_average
    )
    down = dma.dynamic_moduli(
        card, omega * 10**-SENSITIVITY_STEP, grid.temperatures_C, grid.cell_average
    )
    return {
        "log10_aT_fit": np.ones(grid.temperatures_C.size),
        "storage_MPa": (np.asarray(up[0]) - np.asarray(down[0])) / (2 * SENSITIVITY_STEP),
        "tan_delta": (np.asarray(up[2]) - np.asarray(down[2])) / (2 * SENSITIVITY_STEP),
    }


def with_shift_law_bands(result: dict, card, shift_fit: dict, grid: PredictionGrid) -> dict:
    """``result`` (the bands, after :func:`~smpvisco.analysis.uncertainty.total_bands.
    with_total_bands`) with the law's model-form error in its sweep bands, in place.

    Each of ``log10_aT_fit``, ``storage_MPa``, ``tan_delta`` gets ``shift_law_error`` (one
    sigma per grid temperature) and its ``total_lo_<pct>`` / ``total_hi_<pct>`` widened;
    ``result["shift_law"]`` says by how much. Without a ``model_form`` record (a run before
    it existed) or where the law's sigma is 0 everywhere, nothing changes.

    Parameters
    ----------
    result : dict
    card : PronySeries
        The data's card (its shift law).
    shift_fit : dict
        ``shift_fit.json``, with its ``model_form`` block.
    grid : PredictionGrid
    """
    record = shift_fit.get("model_form")
    if not record:
        return result
    sigma = law_sigma_at(record, shift_fit, grid.temperatures_C)
    result["shift_law"] = {
        "law": record["selected"],
        "model_form_sigma": record["selected_model_form_sigma"],
        "max_law_sigma": float(np.max(sigma)),
        "birge_factor": record["birge_factor"],
        "model_form_dominates": record["model_form_dominates"],
    }
    if not np.any(sigma > 0):
        return result
    levels = [float(level) for level in result["levels"]]
    errors = {
        key: np.abs(sensitivity) * sigma
        for key, sensitivity in sensitivities(card, grid).items()
        if key in result
    }
    for key in TEMPERATURE_SCALARS:
        if key in result:
            errors[key] = _temperature_error(result[key], record, shift_fit, card)
    for key, error in errors.items():
        _widen(result[key], error, levels)
    return result


# sweep scalars read at one reduced frequency: a law error d at T moves them by d / |f'(T)|
TEMPERATURE_SCALARS = (
    "scalar:tan_delta_peak_C",
    "scalar:transition_onset_C",
    "scalar:transition_end_C",
)


def _temperature_error(entry: dict, record: dict, shift_fit: dict, card) -> np.ndarray:
    """sigma of a sweep temperature from the law's sigma there: s(T) / |d log10 a / dT|
    (the sweep's features sit at fixed reduced frequency omega a(T))."""
    T = np.asarray(entry["median"], dtype=float)
    out = np.zeros(T.size)
    finite = np.isfinite(T)
    if np.any(finite):
        slope = np.abs(np.asarray(card.shift.dlog10a_dT(T[finite]), dtype=float))
        with np.errstate(divide="ignore"):
            out[finite] = law_sigma_at(record, shift_fit, T[finite]) / slope
    return np.where(np.isfinite(out), out, 0.0)


def _widen(entry: dict, error: np.ndarray, levels) -> None:
    """The entry's total band widened in quadrature by ``z error`` at each level."""
    entry["shift_law_error"] = error.tolist()
    median = np.asarray(entry["median"], dtype=float)
    for level in levels:
        pct = int(round(100 * level))
        extra = float(norm.ppf(0.5 + level / 2)) * error
        lo = np.asarray(entry.get(f"total_lo_{pct}", entry[f"lo_{pct}"]), dtype=float)
        hi = np.asarray(entry.get(f"total_hi_{pct}", entry[f"hi_{pct}"]), dtype=float)
        entry[f"total_lo_{pct}"] = (median - np.hypot(median - lo, extra)).tolist()
        entry[f"total_hi_{pct}"] = (median + np.hypot(hi - median, extra)).tolist()
