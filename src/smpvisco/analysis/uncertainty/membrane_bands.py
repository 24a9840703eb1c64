"""Bands on the membrane's claim-8 temperatures and hole aspect ratios.

The FE membrane protocol (``smpvisco.fe.driver``) is run on the Prony card of each of the
first ``uncertainty.membrane.replicates`` bootstrap replicates
(``smpvisco.analysis.uncertainty``), on the workflow's card, and on the reference cards of
its route (``smpvisco.analysis.uncertainty.card_references.reference_cards``). The bands
are those of the strip predictions (``smpvisco.analysis.uncertainty.strip_bands``) with the
membrane as one more case:
percentile bands of the replicates (noise), and the total band, the noise band widened on
each side by the larger of |card - refined card| (discretisation) and |card -
least-squares card| (model form; a least-squares card has no model-form reference and
widens by the discretisation error alone).

Resolution. The claim temperatures are read off the output increments of the heating
segment (2 degC at the default 1 degC/min and ``max_temperature_increment_C``).
``smpvisco.fe.holes.recovery_sequence`` interpolates the onset and the completion linearly
between increments, but takes the most-open and most-closed temperatures at the increment
where the mean aspect ratio is extreme: those are quantised to the increment, and replicate
cards that differ by less than that give the same reading. Beside the quantised readings
this module therefore gives ``most_open_vertex_C`` and ``most_closed_vertex_C``, the vertex
of the parabola through the extreme increment and its two neighbours (:func:`extremum_vertex`),
and bands those as well. The mesh's own error is reported beside the bands, not added
(:data:`MESH_BOUND_C`), as the strip bands report the time-step error.
"""

from __future__ import annotations

import math

import numpy as np

from smpvisco.analysis.studies.mesh_convergence import (
    READ_AT_INCREMENT,
    TEMPERATURES,
    heating_increment,
)
from smpvisco.analysis.uncertainty.strip_bands import strip_bands, with_total_strip_bands
from smpvisco.fe.holes import aspect_heating_curve

ASPECTS = ("aspect_start", "aspect_open", "aspect_closed", "aspect_end")
# the sub-increment estimate of each temperature read at an increment
VERTEX = {key: key.replace("_C", "_vertex_C") for key in sorted(READ_AT_INCREMENT)}
CASE = "membrane"  # the one case of the strip-band functions
REFERENCES = ("refined", "least_squares")
# max |T - T_finest| over the four claim temperatures against the finest completed mesh
# (8,192 hexahedra), measured by `snakemake mesh_convergence` on the identified
# card of the default configuration (table in docs/fe-membrane.md); per mesh key
MESH_BOUND_C = {"mesh_ci": 0.90, "mesh": 0.35, "mesh_fine": 0.12}


def extremum_vertex(T, y, index: int) -> float:
    """Abscissa of the vertex of the parabola through points ``index - 1 .. index + 1``.

    Parameters
    ----------
    T : array_like
        Increasing abscissae (temperatures of the increments, possibly unequal steps).
    y : array_like
        Values at ``T`` (the mean aspect ratio); ``y[index]`` an extreme value.
    index : int
        The extreme point.

    Returns
    -------
    float
        The vertex, clipped to [T[index - 1], T[index + 1]]; ``T[index]`` at an end of the
        curve or where the three points are collinear.
    """
    T, y = np.asarray(T, dtype=float), np.asarray(y, dtype=float)
    if index <= 0 or index >= T.size - 1:
        return float(T[index])
    t0, t1, t2 = T[index - 1 : index + 2]
    y0, y1, y2 = y[index - 1 : index + 2]
    # divided differences of the interpolating parabola y = a + b (t - t1) + c (t - t1)^2 ...
    s01, s12 = (y1 - y0) / (t1 - t0), (y2 - y1) / (t2 - t1)
    curvature = (s12 - s01) / (t2 - t0)
    if curvature == 0.0:
        return float(t1)
    # ... whose slope at t is s01 + curvature (2 t - t0 - t1): zero at the vertex
    vertex = 0.5 * (t0 + t1) - s01 / (2.0 * curvature)
    return float(np.clip(vertex, t0, t2))


def _vertex_of(curve, value: float) -> float:
    if curve is None or not math.isfinite(value):
        return float("nan")
    T, aspect = curve
    matches = np.flatnonzero(np.isclose(T, value, rtol=0.0, atol=1e-9))
    return extremum_vertex(T, aspect, int(matches[-1])) if matches.size else float("nan")


def membrane_predictions(metrics: dict, holes, segment: str) -> dict:
    """The claim-8 temperatures and the hole aspect ratios of one membrane run.

    Parameters
    ----------
    metrics : dict
        The run's metrics.json (``smpvisco.fe.driver.run_membrane``).
    holes : pandas.DataFrame
        The run's holes.csv.
    segment : str
        The heating segment of the recovery metric (``membrane.recovery_segment``).

    Returns
    -------
    dict
        The four temperatures as ``recovery_sequence`` reads them, the vertex estimates of
        the two read at an increment, the aspect ratios at the start, most open, most closed
        and end of the heating, and the mean aspect ratio at the end of each programming
        segment (``pattern_<segment>_aspect_ratio``). NaN where the run shows no feature.
    """
    recovery = metrics.get("recovery") or {}

    def value(key):
        v = recovery.get(key)
        return float("nan") if v is None else float(v)

    out = {key: value(key) for key in (*TEMPERATURES, *ASPECTS)}
    curve = aspect_heating_curve(holes, segment)
    for key, vertex in VERTEX.items():
        out[vertex] = _vertex_of(curve, out[key])
    for name, shape in (metrics.get("pattern") or {}).items():
        if name != segment:
            out[f"pattern_{name}_aspect_ratio"] = float(shape["aspect_ratio_mean"])
    return out


def _flat(entry: dict) -> dict:
    """A one-element band entry of the strip-band functions as scalars."""
    return {k: (v[0] if isinstance(v, list) and len(v) == 1 else v) for k, v in entry.items()}


def membrane_bands(
    replicates: list[dict], point: dict, *, refined: dict, least_squares: dict | None, levels
) -> dict:
    """Noise and total bands of every :func:`membrane_predictions` quantity.

    Parameters
    ----------
    replicates : list of dict
        :func:`membrane_predictions` of each replicate card's run.
    point, refined, least_squares : dict
        The same of the workflow's card and of its reference cards
        (``smpvisco.analysis.uncertainty.card_references.reference_cards``): the refined card
        (discretisation) and the least-squares card (model form; None for a least-squares
        card, which has no model-form reference: ``model_form_error`` is then None and the
        total band widens by the discretisation error alone).
    levels : sequence of float
        Central band levels (0.9: the 5-95 % percentiles).

    Returns
    -------
    dict
        ``n_replicates``, ``levels`` and ``quantities``: per quantity ``median``,
        ``lo_<pct>`` / ``hi_<pct>`` (noise), ``card``, ``discretisation_error``,
        ``model_form_error``, ``total_error`` and ``total_lo_<pct>`` / ``total_hi_<pct>``.
    """
    if len(replicates) < 2:
        raise ValueError(f"membrane bands need two replicate runs or more, got {len(replicates)}")
    keys = list(point)
    cases = [{"cases": {CASE: {k: r.get(k, float("nan")) for k in keys}}} for r in replicates]
    bands = strip_bands(cases, levels=levels)
    with_total_strip_bands(
        bands,
        {"cases": {CASE: point}},
        refined={"cases": {CASE: refined}},
        least_squares=None if least_squares is None else {"cases": {CASE: least_squares}},
    )
    return {
        "n_replicates": bands["n_replicates"],
        "levels": bands["levels"],
        "quantities": {k: _flat(v) for k, v in bands["cases"][CASE].items()},
    }


def resolution(steps, segment: str, mesh_key: str) -> dict:
    """The FE's own resolution of the claim temperatures, reported beside the bands.

    Parameters
    ----------
    steps : pandas.DataFrame
        steps.csv of the workflow card's run (``temperature_C``, ``segment``).
    segment : str
        The heating segment.
    mesh_key : str
        The mesh of the runs (``membrane.mesh_key``).

    Returns
    -------
    dict
        ``heating_increment_C`` (largest step of the heating segment), which temperatures
        are quantised to it and how the others are interpolated, and ``mesh_bound_C`` (None
        for a mesh the convergence study did not measure).
    """
    return {
        "heating_increment_C": heating_increment(steps["temperature_C"], steps["segment"], segment),
        "quantised_to_increment": sorted(READ_AT_INCREMENT),
        "interpolation": (
            "onset_C and complete_C: linear between the increments on either side of the "
            "crossing; most_open_C and most_closed_C: the increment where the mean aspect "
            "ratio is extreme (quantised); *_vertex_C: vertex of the parabola through that "
            "increment and its two neighbours"
        ),
        "mesh_key": mesh_key,
        "mesh_bound_C": MESH_BOUND_C.get(mesh_key),
        "mesh_bound_reference": "max |T - T_finest| of the four temperatures, finest "
        "completed mesh 8,192 hexahedra (one layer), mesh-convergence study",
    }
