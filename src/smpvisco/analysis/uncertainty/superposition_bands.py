"""The superposition's error in the bands: how far a card on one master curve may be off
when the data prefer two relaxation processes with shift laws of their own.

The shift step fits both hypotheses to the segments
(:mod:`smpvisco.identification.shift.two_process`, ``shift_fit.json`` ``two_process``). The
difference of their predictions, |two - single|, is what the single master curve gets wrong
if the two-process model is right; weighted by that model's Akaike weight w, it is the
superposition's error of the card. Like the card's deterministic errors
(:mod:`smpvisco.analysis.uncertainty.total_bands`) it is a bias, not a spread: it widens
each side of the total band by

    w max |two - single|, over half a tau spacing either side in reduced position,

(the running maximum, since the difference crosses zero where the card's error need not),
for E(t) at T_ref, E' and tan d of the sweep, where the reduced time lies inside the data's
(:func:`~smpvisco.identification.shift.two_process.within_data`): outside it both models
extrapolate. The scalars read off the sweep are not widened.
"""

from __future__ import annotations

import numpy as np

from smpvisco.analysis.uncertainty.replicate_predictions import PredictionGrid
from smpvisco.analysis.uncertainty.total_bands import local_envelope
from smpvisco.identification.shift.two_process import (
    model_predictions,
    single_shift,
    within_data,
)

QUANTITIES = ("log10_E", "storage_MPa", "tan_delta")


def superposition_errors(record: dict, grid: PredictionGrid) -> dict:
    """w x the local envelope of |two - single| per quantity on ``grid`` (module docstring),
    0 outside the data's reduced times."""
    single = model_predictions(record, "single", grid)
    two = model_predictions(record, "two", grid)
    inside = within_data(record, grid)
    law = single_shift(record)
    log10a = np.asarray(law.log10a(grid.temperatures_C), dtype=float)
    position = {"log10_E": np.asarray(grid.log10_t, dtype=float)}
    position.update(storage_MPa=log10a, tan_delta=log10a)
    half = 0.5 * float(np.median(np.diff(record["log10_tau"])))
    weight = float(record["weight_two"])
    out = {}
    for key in QUANTITIES:
        difference = np.where(inside[key], np.abs(two[key] - single[key]), 0.0)
        out[key] = weight * local_envelope(difference, position[key], half)
    return out


def with_superposition_bands(result: dict, shift_fit: dict, grid: PredictionGrid) -> dict:
    """``result`` (the bands after the card's and the shift law's widening) with each
    quantity's total band widened by :func:`superposition_errors`, in place.

    Each widened entry gets ``superposition_error``; ``result["superposition"]`` says by
    how much (the Akaike weight, delta AICc, the largest widening per quantity). Without a
    ``two_process`` record (frequency sweeps, a given master curve, a run before it
    existed) nothing changes.
    """
    record = shift_fit.get("two_process")
    if not record:
        return result
    errors = superposition_errors(record, grid)
    levels = [int(round(100 * level)) for level in result["levels"]]
    result["superposition"] = {
        "family": record["family"],
        "weight_two": record["weight_two"],
        "delta_aicc": record["delta_aicc"],
        "max_error": {key: float(np.max(value)) for key, value in errors.items()},
    }
    for key, error in errors.items():
        if key not in result:
            continue
        entry = result[key]
        entry["superposition_error"] = error.tolist()
        for pct in levels:
            lo = np.asarray(entry.get(f"total_lo_{pct}", entry[f"lo_{pct}"]), dtype=float)
            hi = np.asarray(entry.get(f"total_hi_{pct}", entry[f"hi_{pct}"]), dtype=float)
            entry[f"total_lo_{pct}"] = (lo - error).tolist()
            entry[f"total_hi_{pct}"] = (hi + error).tolist()
    return result
