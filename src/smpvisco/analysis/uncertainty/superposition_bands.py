"""The superposition's error in the bands: how far a card on one master curve may be off
when the data prefer two relaxation processes with shift laws of their own.

The shift step fits both hypotheses to the segments
(:mod:`smpvisco.identification.shift.two_process`, ``shift_fit.json`` ``two_process``). The
difference of their predictions, |two - single|, is what the single master curve gets wrong
if the two-process model is right; weighted by that model's Akaike weight w, it is the
superposition's error of the card. Like the card's deterministic errors
(:mod:`smpvisco.analysis.uncertainty.total_bands`) it is a bias, not a spread. The
two-process model is itself estimated from noisy points, and where its second law rests on
few isotherms its prediction is loose: its linearised standard error s_two
(:func:`~smpvisco.identification.shift.two_process_predictions.model_spread`) bounds how far the
estimated difference may be from the card's actual error. Each side of the total band at
level p is widened by

    w (max |two - single| + z_p max s_two), each maximum over half a tau spacing either
    side in reduced position,

(running maxima, since the difference crosses zero where the card's error need not; z_p
the normal quantile of the level), for E(t) at T_ref, E' and tan d of the sweep, where the
reduced time lies inside the data's
(:func:`~smpvisco.identification.shift.two_process_predictions.within_data`): outside it both models
extrapolate. The scalars read off the sweep are not widened.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import norm

from smpvisco.analysis.uncertainty.replicate_predictions import PredictionGrid
from smpvisco.analysis.uncertainty.total_bands import local_envelope
from smpvisco.identification.shift.two_process_predictions import (
    model_predictions,
    model_spread,
    single_shift,
    within_data,
)

QUANTITIES = ("log10_E", "storage_MPa", "tan_delta")


def superposition_errors(record: dict, grid: PredictionGrid, level: float = 0.9) -> dict:
    """w x the local envelope of |two - single| + z_p s_two per quantity on ``grid``
    (module docstring), 0 outside the data's reduced times."""
    parts = superposition_parts(record, grid)
    return {key: _widening(parts, key, level) for key in QUANTITIES}


def _widening(parts: dict, key: str, level: float) -> np.ndarray:
    """Each side's widening of ``key`` at ``level``: difference + z_p spread."""
    return parts["difference"][key] + float(norm.ppf(0.5 + level / 2)) * parts["spread"][key]


def superposition_parts(record: dict, grid: PredictionGrid) -> dict:
    """``difference`` (w x envelope of |two - single|) and ``spread`` (w x envelope of the
    two-process model's standard error), per quantity, 0 outside the data's reduced times."""
    single = model_predictions(record, "single", grid)
    two = model_predictions(record, "two", grid)
    spread = model_spread(record, grid, two)
    inside = within_data(record, grid)
    log10a = np.asarray(single_shift(record).log10a(grid.temperatures_C), dtype=float)
    position = {"log10_E": np.asarray(grid.log10_t, dtype=float)}
    position.update(storage_MPa=log10a, tan_delta=log10a)
    half = 0.5 * float(np.median(np.diff(record["log10_tau"])))
    weight = float(record["weight_two"])

    def envelope(values, key):
        values = np.where(inside[key], values, 0.0)
        return weight * local_envelope(values, position[key], half)

    return {
        "difference": {k: envelope(np.abs(two[k] - single[k]), k) for k in QUANTITIES},
        "spread": {k: envelope(spread[k], k) for k in QUANTITIES},
    }


def with_superposition_bands(result: dict, shift_fit: dict, grid: PredictionGrid) -> dict:
    """``result`` (the bands after the card's and the shift law's widening) with each
    quantity's total band widened by :func:`superposition_errors` at each level, in place.

    Each widened entry gets ``superposition_difference`` and ``superposition_spread`` (the
    two parts, :func:`superposition_parts`) and ``superposition_error`` (their sum at the
    first level); ``result["superposition"]`` says by how much (the Akaike weight, delta
    AICc, the largest widening per quantity). Without a ``two_process`` record (frequency
    sweeps, a given master curve, a run before it existed) nothing changes.
    """
    record = shift_fit.get("two_process")
    if not record:
        return result
    parts = superposition_parts(record, grid)
    levels = [float(level) for level in result["levels"]]
    widening = {}
    for key in QUANTITIES:
        if key not in result:
            continue
        entry = result[key]
        entry["superposition_difference"] = parts["difference"][key].tolist()
        entry["superposition_spread"] = parts["spread"][key].tolist()
        for level in levels:
            pct = int(round(100 * level))
            error = _widening(parts, key, level)
            if level == levels[0]:
                entry["superposition_error"] = error.tolist()
                widening[key] = float(np.max(error))
            lo = np.asarray(entry.get(f"total_lo_{pct}", entry[f"lo_{pct}"]), dtype=float)
            hi = np.asarray(entry.get(f"total_hi_{pct}", entry[f"hi_{pct}"]), dtype=float)
            entry[f"total_lo_{pct}"] = (lo - error).tolist()
            entry[f"total_hi_{pct}"] = (hi + error).tolist()
    result["superposition"] = {
        "family": record["family"],
        "weight_two": record["weight_two"],
        "delta_aicc": record["delta_aicc"],
        "max_error": widening,
    }
    return result
