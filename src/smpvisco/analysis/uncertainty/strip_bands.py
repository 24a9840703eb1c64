"""Bands on the strip predictions (Figs. 4-6) and the temperature-memory map.

Each bootstrap replicate carries its own Prony card (``smpvisco.analysis.uncertainty``). The
strip protocols run on every card give the spread of the recovery curves and of the
temperatures read off them (T at 10/50/90 % recovery, the separation and merge temperatures
of the dual-programming pairs) that the data's noise causes. Percentile bands as for the
identification, and beside them the "total" band: the noise band widened by the card's
deterministic errors, estimated as for the identification by running the same protocols on
the reference cards of the card's route
(``smpvisco.analysis.uncertainty.card_references.reference_cards``):
for a staircase card the refined card (discretisation) and the least-squares card (model
form) of the same master curve; for a least-squares card the least-squares card on four
times the terms (discretisation) and no model-form reference, so that its total band
widens by the discretisation error alone (:func:`with_total_strip_bands`). The strip
simulation's own time-step error is reported beside them by the half-step convergence of
the point estimate, not added.

The temperature-memory map runs the temperature-memory template over a grid of
programming temperatures and heating rates: the paper's claim 4 (recovery starts higher for
a higher programming temperature) as a continuous law rather than three points.
"""

from __future__ import annotations

import copy

import numpy as np

from smpvisco.analysis.claims.recovery import (
    heating_curve,
    merge_temperature,
    recovery_metrics,
    recovery_phase,
    separation_temperature,
)
from smpvisco.analysis.uncertainty.percentile_bands import percentile_band
from smpvisco.identification.prony import PronySeries
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import protocols_from_config
from smpvisco.mechanics.uniaxial import StepControl, run_protocol

CURVE_POINTS = 141  # recovery curves resampled on this many temperatures for the bands


def _material(card: dict):
    series = PronySeries.from_dict(card, "replicate card")
    return ViscoelasticMaterial.from_prony(series.to_dict()), series.shift


def _runs(card: dict, protocols: dict, settings: dict):
    """(case, protocol, frame, recovery metrics) of every protocol run on one card."""
    material, shift = _material(card)
    control = StepControl.from_dict(settings["step_control"])
    m = settings["metrics"]
    for case, protocol in protocols.items():
        frame = run_protocol(material, shift, protocol, control).frame
        metrics = recovery_metrics(
            frame,
            unload_segment=m["unload_segment"],
            levels=m["levels"],
            smoothing_C=m["rate_smoothing_C"],
        )
        yield case, protocol, frame, metrics


def _level_temperatures(metrics: dict, levels) -> dict:
    return {
        f"T_recovery_{int(round(100 * level))}_C": metrics.get(
            f"T_recovery_{int(round(100 * level))}_C", float("nan")
        )
        for level in levels
    }


def strip_predictions(card: dict, protocols: dict, settings: dict) -> dict:
    """Every protocol of ``protocols`` on one card: recovery temperatures and curves.

    Parameters
    ----------
    card : dict
        A Prony card (``PronySeries.to_dict``).
    protocols : dict
        Case name -> ``Protocol``.
    settings : dict
        ``step_control`` (StepControl keys), ``metrics`` (the ``recovery.metrics`` section),
        ``dual_pairs`` ({"separation": [a, b], "merge": [c, d]}), ``dual_threshold_strain``,
        ``dual_measure``.

    Returns
    -------
    dict
        Per case the level temperatures, shape fixity and the strain of the recovery
        segment on a uniform temperature grid; the dual separation and merge temperatures.
    """
    m = settings["metrics"]
    out, curves = {"cases": {}}, {}
    for case, _, frame, metrics in _runs(card, protocols, settings):
        if m["recovery_segment"] in set(frame["segment"]):
            curve = heating_curve(frame, m["recovery_segment"])
            curves[case] = curve
            x_name, x = "temperature_C", curve["temperature_C"].to_numpy()
        else:  # recovery through holds (multi-stage): against time after the unloading
            curve = recovery_phase(frame, m["unload_segment"])
            x_name, x = "time_s", curve["time_s"].to_numpy() - curve["time_s"].iloc[0]
        grid = np.linspace(x[0], x[-1], CURVE_POINTS)
        out["cases"][case] = {
            **_level_temperatures(metrics, m["levels"]),
            "shape_fixity": metrics["shape_fixity"],
            "curve_x": grid.tolist(),
            "curve_x_name": x_name,
            "curve_strain": np.interp(grid, x, curve["strain"].to_numpy()).tolist(),
        }
    pairs = settings.get("dual_pairs", {})
    measure = settings.get("dual_measure", "strain")
    threshold = settings.get("dual_threshold_strain", 0.01)
    if pairs.get("separation") and all(c in curves for c in pairs["separation"]):
        a, b = pairs["separation"]
        out["separation_C"] = separation_temperature(
            curves[a], curves[b], threshold, column=measure
        )
    if pairs.get("merge") and all(c in curves for c in pairs["merge"]):
        a, b = pairs["merge"]
        out["merge_C"] = merge_temperature(curves[a], curves[b], threshold, column=measure)
    return out


def strip_bands(replicates: list[dict], levels=(0.9, 0.95)) -> dict:
    """Percentile bands over the replicates' :func:`strip_predictions`.

    Returns
    -------
    dict
        Per case: bands of each level temperature, of the shape fixity, and of the curve
        (on the first replicate's grid, the same for every replicate of a case because the
        recovery segment's temperatures and durations are set by the protocol); bands of
        the separation and merge temperatures.
    """
    out = {"n_replicates": len(replicates), "levels": list(levels), "cases": {}}
    for case, first in replicates[0]["cases"].items():
        entry = {}
        for key in first:
            if key in ("curve_x", "curve_x_name"):
                entry[key] = first[key]
                continue
            stacked = [r["cases"][case][key] for r in replicates]
            values = np.asarray(stacked, dtype=float)
            entry[key] = percentile_band(values if values.ndim > 1 else values[:, None], levels)
        out["cases"][case] = entry
    for key in ("separation_C", "merge_C"):
        if key in replicates[0]:
            values = np.asarray([[r.get(key, np.nan)] for r in replicates], dtype=float)
            out[key] = percentile_band(values, levels)
    return out


def _errors(point, reference, keys) -> dict:
    """|point - reference| per key (element-wise for curves); NaN where either is missing."""
    out = {}
    for key in keys:
        a = np.atleast_1d(np.asarray(point.get(key, np.nan), dtype=float))
        b = np.atleast_1d(np.asarray(reference.get(key, np.nan), dtype=float))
        out[key] = np.abs(a - b) if a.shape == b.shape else np.full(a.shape, np.nan)
    return out


def _widen(entry: dict, errors: dict, point, levels) -> None:
    """``entry`` (a percentile band) completed with the point value, both errors and the
    total band: the noise band widened by the larger error (a model-form error of None,
    no reference of that kind: by the discretisation error alone, and recorded as None)."""
    discretisation, model_form = errors["discretisation"], errors["model_form"]
    widen = discretisation if model_form is None else np.fmax(discretisation, model_form)
    entry["card"] = np.atleast_1d(np.asarray(point, dtype=float)).tolist()
    entry["discretisation_error"] = discretisation.tolist()
    entry["model_form_error"] = None if model_form is None else model_form.tolist()
    entry["total_error"] = widen.tolist()
    for level in levels:
        pct = int(round(100 * level))
        entry[f"total_lo_{pct}"] = (np.asarray(entry[f"lo_{pct}"]) - widen).tolist()
        entry[f"total_hi_{pct}"] = (np.asarray(entry[f"hi_{pct}"]) + widen).tolist()


def with_total_strip_bands(
    bands: dict, point: dict, *, refined: dict, least_squares: dict | None = None
) -> dict:
    """The strip bands with ``total_lo_<pct>`` / ``total_hi_<pct>`` beside the noise band.

    As for the identification (``smpvisco.analysis.uncertainty``): the card's deterministic
    errors are its differences from the reference cards of its route, run through the same
    protocols: ``refined`` (discretisation) and ``least_squares`` (model form); the noise
    band is widened on each side by the larger of the two. A route without a model-form
    reference (a least-squares card, ``card_references.reference_cards``) widens by the
    discretisation error alone, and its entries say ``model_form_error: None``.

    Parameters
    ----------
    bands : dict
        :func:`strip_bands`.
    point, refined : dict
        :func:`strip_predictions` of the workflow's card and of the discretisation
        reference (the refined card of the route).
    least_squares : dict or None
        :func:`strip_predictions` of the model-form reference (the staircase's
        least-squares card); None: the route has none.

    Returns
    -------
    dict
        ``bands``, completed in place: every banded entry also carries ``card`` (the
        card's own value), ``discretisation_error``, ``model_form_error`` and
        ``total_error``.
    """
    levels = bands["levels"]
    others = {"discretisation": refined, "model_form": least_squares}

    def errors_of(ours: dict, reference_of, keys) -> dict:
        return {
            kind: None if other is None else _errors(ours, reference_of(other), keys)
            for kind, other in others.items()
        }

    for case, entry in bands["cases"].items():
        keys = [k for k in entry if k not in ("curve_x", "curve_x_name")]
        ours = point["cases"][case]
        errors = errors_of(ours, lambda other, c=case: other["cases"].get(c, {}), keys)
        for key in keys:
            by_kind = {kind: None if e is None else e[key] for kind, e in errors.items()}
            _widen(entry[key], by_kind, ours[key], levels)
    for key in ("separation_C", "merge_C"):
        if key in bands:
            errors = errors_of(point, lambda other: other, [key])
            by_kind = {kind: None if e is None else e[key] for kind, e in errors.items()}
            _widen(bands[key], by_kind, point.get(key, np.nan), levels)
    return bands


def map_protocols(
    family_spec: dict, *, family: str, programming, heating_rates, parameter, rate_segment
) -> dict:
    """The temperature-memory template on a grid of programming temperatures and rates.

    Parameters
    ----------
    family_spec : dict
        The protocol family (``protocols.<family>`` of the config: a template with cases).
    family : str
        Its name (error messages name it).
    programming : sequence of float
        Programming temperatures, substituted for the template's ``parameter``.
    heating_rates : sequence of float
        Rates (degC/min) of the segment ``rate_segment``.
    parameter : str
        The template's programming-temperature placeholder (``Td``).
    rate_segment : str
        The heating segment whose rate the map varies.

    Returns
    -------
    dict
        Case name ``map_<Td>_<rate>`` -> Protocol, with ``parameters`` {Td, rate}.
    """
    spec = copy.deepcopy(family_spec)
    spec.pop("cases", None)
    matched = [s for s in spec["segments"] if s.get("name") == rate_segment]
    if len(matched) != 1:
        raise ValueError(f"protocols.{family}: no single segment named {rate_segment!r}")
    matched[0]["rate_C_per_min"] = "{heating_rate}"
    spec["cases"] = [
        {"name": f"map_{Td:g}_{rate:g}", parameter: float(Td), "heating_rate": float(rate)}
        for Td in programming
        for rate in heating_rates
    ]
    return protocols_from_config({family: spec})


def map_table(card: dict, protocols: dict, settings: dict, parameter: str) -> list[dict]:
    """One row per map protocol: programming temperature, rate, level temperatures."""
    m = settings["metrics"]
    rows = []
    for case, protocol, _, metrics in _runs(card, protocols, settings):
        rows.append(
            {
                "case": case,
                "programming_C": protocol.parameters[parameter],
                "heating_rate_C_per_min": protocol.parameters["heating_rate"],
                "shape_fixity": metrics["shape_fixity"],
                **_level_temperatures(metrics, m["levels"]),
            }
        )
    return rows


def _map_errors(point: list[dict], key: str, others: dict) -> dict:
    """|point - reference| of column ``key`` per row, for each reference kind given."""
    ours = np.array([row[key] for row in point], dtype=float)
    return {
        kind: np.abs(ours - np.array([row[key] for row in other], dtype=float))
        for kind, other in others.items()
        if other is not None
    }


def map_with_bands(
    point: list[dict],
    replicates: list[list[dict]],
    levels=(0.9,),
    *,
    refined: list[dict] | None = None,
    least_squares: list[dict] | None = None,
) -> list[dict]:
    """The point map with percentile columns ``<T key>_lo_<pct>`` / ``_hi_<pct>`` per row.

    Given the map of the discretisation reference (``refined``: :func:`map_table` of the
    route's refined card on the same protocols), also ``<T key>_discretisation_error`` and
    the total band ``<T key>_total_lo_<pct>`` / ``_total_hi_<pct>``: the noise band widened
    by the larger error, as for the strip bands (:func:`with_total_strip_bands`). With the
    map of the model-form reference (``least_squares``) also ``<T key>_model_form_error``;
    a route without one (a least-squares card) has no such column, and its total band
    widens by the discretisation error alone.
    """
    keys = [k for k in point[0] if k.startswith("T_recovery_") or k == "shape_fixity"]
    rows = [dict(row) for row in point]
    if len(replicates) < 2:
        return rows
    for key in keys:
        values = np.array([[r[i][key] for i in range(len(point))] for r in replicates])
        band = percentile_band(values, levels)
        for pct_key, column in band.items():
            if pct_key == "median":
                continue
            for row, value in zip(rows, column, strict=True):
                row[f"{key}_{pct_key}"] = value
        if refined is None:
            continue
        errors = _map_errors(point, key, {"discretisation": refined, "model_form": least_squares})
        widen = np.fmax.reduce(list(errors.values()))
        for i, row in enumerate(rows):
            for kind, error in errors.items():
                row[f"{key}_{kind}_error"] = float(error[i])
            for level in levels:
                pct = int(round(100 * level))
                row[f"{key}_total_lo_{pct}"] = row[f"{key}_lo_{pct}"] - float(widen[i])
                row[f"{key}_total_hi_{pct}"] = row[f"{key}_hi_{pct}"] + float(widen[i])
    return rows


def strip_band_metrics(bands: dict) -> dict:
    """Flat metrics: per case and level temperature the median and the intervals."""
    out = {"n_replicates": bands["n_replicates"]}

    def first(band):
        # a model-form error of None (no reference of that kind) stays None
        return {k: None if v is None else v[0] for k, v in band.items()}

    for case, entry in bands["cases"].items():
        for key, band in entry.items():
            if key.startswith("T_recovery_") or key == "shape_fixity":
                out[f"{case}_{key}"] = first(band)
    for key in ("separation_C", "merge_C"):
        if key in bands:
            out[key] = first(bands[key])
    return out
