"""The card's deterministic errors and the total bands they widen.

Both references (:mod:`smpvisco.analysis.uncertainty.card_references`) estimate the same
error of the card, so the "total" band widens the noise band on each side by the larger of
the two (their sum would count the shared part twice). Whether either band covers the
truth is measured by :mod:`smpvisco.analysis.uncertainty.coverage_realisations`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from smpvisco.analysis.uncertainty.percentile_bands import ARRAY_KEYS
from smpvisco.analysis.uncertainty.replicate_predictions import (
    SWEEP_SCALARS,
    PredictionGrid,
    sweep_predictions,
)
from smpvisco.identification import dma


def _card_predictions(series, grid: PredictionGrid) -> dict:
    storage, _, tan = dma.dynamic_moduli(
        series, 2.0 * np.pi * grid.frequency_hz, grid.temperatures_C, grid.cell_average
    )
    return {
        "log10_E": np.log10(series.relaxation_modulus(10.0**grid.log10_t)),
        "storage_MPa": np.asarray(storage),
        "tan_delta": np.asarray(tan),
    }


def local_envelope(values: np.ndarray, position: np.ndarray, half_window: float) -> np.ndarray:
    """Running maximum of ``values`` over the points within ``half_window`` of each."""
    near = np.abs(position[:, None] - position[None, :]) <= half_window
    return np.max(np.where(near, values[None, :], 0.0), axis=1)


def card_difference(card, other, grid: PredictionGrid) -> dict:
    """|card - other card| of the card's predictions, as a local envelope.

    The staircase's error ripples with the tau spacing of the card; where the estimate
    |card - other| crosses zero the true error need not, since the other card has a
    (smaller) ripple of its own. The estimate is therefore the running maximum over half a
    tau spacing either side in reduced log time: log10 t for E(t), log10 a(T) for the sweep.

    Parameters
    ----------
    card, other : PronySeries
        The card of the workflow and a card of the same master curve by another route:
        the refined card (:func:`refined_card`, the discretisation error) or the
        least-squares card (:func:`least_squares_card`, the model-form error).
    grid : PredictionGrid

    Returns
    -------
    dict
        ``log10_E``, ``storage_MPa``, ``tan_delta``: one non-negative error per grid point.
    """
    half = 0.5 * float(np.median(-np.diff(np.log10(card.tau))))
    # the envelope needs the ripple resolved: evaluate on at least 20 points per decade of
    # reduced time, then read it at the grid points
    lo, hi = float(np.min(grid.log10_t)), float(np.max(grid.log10_t))
    dense = replace(grid, log10_t=np.linspace(lo, hi, max(int(20 * (hi - lo)), 2) + 1))
    ours, theirs = _card_predictions(card, dense), _card_predictions(other, dense)
    log10a = np.asarray(card.shift.log10a(grid.temperatures_C), dtype=float)
    position = {"log10_E": dense.log10_t, "storage_MPa": log10a, "tan_delta": log10a}
    out = {
        key: local_envelope(np.abs(ours[key] - theirs[key]), position[key], half) for key in ours
    }
    out["log10_E"] = np.interp(grid.log10_t, dense.log10_t, out["log10_E"])
    return {key: value.tolist() for key, value in out.items()}


def scalar_card_difference(card, other, grid: PredictionGrid) -> dict:
    """|card - other card| of the scalars read off the sweep (tan d peak, transition).

    The moduli E_eq, E_glassy, G_eq and kappa follow from rules on the measured modulus
    range that every route shares, and get no such error.
    """
    ours = sweep_predictions(card, grid)["scalars"]
    theirs = sweep_predictions(other, grid)["scalars"]
    return {name: abs(ours[name] - theirs[name]) for name in SWEEP_SCALARS}


def card_errors(card, *, refined, least_squares, grid: PredictionGrid) -> dict:
    """The two deterministic errors of the card's predictions, arrays and sweep scalars.

    Returns
    -------
    dict
        ``discretisation`` (against the refined card) and ``model_form`` (against the
        least-squares card; left out when ``least_squares`` is None): each the array
        keys of :func:`card_difference` and ``scalar:<name>`` keys of
        :func:`scalar_card_difference`.
    """
    out = {}
    for kind, other in (("discretisation", refined), ("model_form", least_squares)):
        if other is None:  # no reference of this kind for the card's route
            continue
        error = card_difference(card, other, grid)
        scalars = scalar_card_difference(card, other, grid)
        error.update({f"scalar:{name}": value for name, value in scalars.items()})
        out[kind] = error
    return out


def with_total_bands(result: dict, discretisation: dict, model_form: dict | None = None) -> dict:
    """Add ``total_lo_<pct>`` / ``total_hi_<pct>``: the noise band widened on each side by
    the larger of the discretisation and the model-form error (module docstring).

    Quantities without either error (the shift factors, the moduli set by rules) get the
    noise band. Each entry also carries ``discretisation_error``, ``model_form_error`` and
    their maximum ``total_error``.

    Parameters
    ----------
    result : dict
        :func:`bands`.
    discretisation, model_form : dict
        Array keys and ``scalar:<name>`` keys (scalars: one number each), as in
        :func:`card_errors`. No ``model_form`` (the route has no model-form reference):
        the total widens by the discretisation error alone and every entry says
        ``model_form_error: None``, not a zero that was never measured.

    Returns
    -------
    dict
        ``result``, completed in place.
    """
    levels = [int(round(100 * level)) for level in result["levels"]]
    keys = [
        *(k for k in ARRAY_KEYS if k in result),
        *(k for k in result if k.startswith("scalar:")),
    ]
    measured = model_form is not None
    model_form = model_form or {}
    for key in keys:
        entry = result[key]
        n = len(entry["median"])
        errors = [
            np.broadcast_to(np.asarray(source.get(key, np.zeros(n)), dtype=float), (n,))
            for source in (discretisation, model_form)
        ]
        widen = np.fmax(*errors)
        entry["discretisation_error"] = errors[0].tolist()
        entry["model_form_error"] = errors[1].tolist() if measured else None
        entry["total_error"] = widen.tolist()
        for pct in levels:
            entry[f"total_lo_{pct}"] = (np.asarray(entry[f"lo_{pct}"]) - widen).tolist()
            entry[f"total_hi_{pct}"] = (np.asarray(entry[f"hi_{pct}"]) + widen).tolist()
    return result
