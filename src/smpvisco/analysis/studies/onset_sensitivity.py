"""What decides the onset temperature of the membrane's recovery (claim 8).

The onset is where the mean hole aspect ratio on the recovery heating has changed by
``onset_fraction`` of its largest change (``smpvisco.fe.holes.recovery_sequence``). The
study varies, one at a time and never to match the paper, the choices that could move it:

- the onset definition (``onset_fraction``), and the extrapolated onset of thermal analysis
  (``extrapolated_onset``: where the tangent at the start of the heating meets the steepest
  tangent before the most-open state): evaluated again on the default run's curve, no new
  run;
- the release step at the fixing temperature (its duration, i.e. the unloading rate);
- holds the paper leaves open: at constant strain after each programming strain ramp (at the
  programming temperatures), before the release (at the fixing temperature), and a rest at
  zero force after the release, before the heating starts;
- the mesh: from the mesh-convergence study (``smpvisco.analysis.studies.mesh_convergence``).

The variants themselves are ``smpvisco.analysis.studies.onset_variants`` (``VARIANTS``,
``variant_section``); ``onset_rows`` tabulates the claim-8 temperatures of each run against
the default.
"""

from __future__ import annotations

import math

import numpy as np

from smpvisco.fe.holes import aspect_heating_curve, recovery_sequence

TEMPERATURES = ("onset_C", "most_open_C", "most_closed_C", "complete_C")
ONSET_FRACTIONS = (0.02, 0.05, 0.10, 0.20, 0.40)


def onset_by_fraction(holes, section: dict, fractions=ONSET_FRACTIONS) -> list[dict]:
    """The claim-8 temperatures of one run's heating curve for other onset definitions.

    Parameters
    ----------
    holes : pandas.DataFrame
        The run's holes.csv.
    section : dict
        The ``membrane:`` section of the run (recovery segment and metric options).
    fractions : sequence of float
        Values of ``onset_fraction`` to evaluate.

    Returns
    -------
    list of dict
        Per fraction: ``onset_fraction`` and the four temperatures (NaN if not reached).
    """
    segment = section.get("recovery_segment", "heat")
    curve = aspect_heating_curve(holes, segment)
    reference = float(holes[holes["step"] == 0]["aspect_ratio"].mean())
    options = dict(section.get("recovery_metric", {}) or {})
    rows = []
    for fraction in fractions:
        options["onset_fraction"] = float(fraction)
        if curve is None:
            seq = {k: math.nan for k in TEMPERATURES}
        else:
            seq = recovery_sequence(*curve, aspect_reference=reference, **options)
        rows.append({"onset_fraction": float(fraction), **{k: seq[k] for k in TEMPERATURES}})
    return rows


def onset_rows(recoveries: dict, default: str = "default") -> list[dict]:
    """Claim-8 temperatures per variant and their shifts from the default run.

    Parameters
    ----------
    recoveries : dict
        Variant name -> the ``recovery`` entry of its metrics.json.
    default : str
        The variant the shifts are taken against.

    Returns
    -------
    list of dict
        Per variant: the four temperatures and ``shift_<name>`` = variant - default.
    """
    base = recoveries[default]
    rows = []
    for name, rec in recoveries.items():
        row = {"variant": name}
        for key in TEMPERATURES:
            value = float(rec.get(key, math.nan))
            row[key] = value
            row[f"shift_{key}"] = value - float(base.get(key, math.nan))
        rows.append(row)
    return rows


def extrapolated_onset(T, aspect, until_C: float) -> float:
    """The extrapolated onset: where the tangent at the start of the heating curve meets the
    steepest tangent before ``until_C`` (the onset of thermal analysis, independent of a
    threshold on the change).

    Parameters
    ----------
    T : array_like
        Temperatures of the heating curve, increasing.
    aspect : array_like
        Mean hole aspect ratio there.
    until_C : float
        End of the search for the steepest tangent (the most-open temperature).

    Returns
    -------
    float
        The temperature of the intersection; NaN when there are fewer than two increments
        before ``until_C`` or the two tangents are parallel.
    """
    T, ar = np.asarray(T, dtype=float), np.asarray(aspect, dtype=float)
    rising = np.concatenate([[True], np.diff(T) > 0])  # a repeated temperature has no slope
    T, ar = T[rising], ar[rising]
    n = int(np.searchsorted(T, until_C, side="right"))
    if n < 3:
        return math.nan
    slopes = np.diff(ar[:n]) / np.diff(T[:n])
    k = int(np.argmax(np.abs(slopes)))
    if slopes[k] == slopes[0]:
        return math.nan
    # start tangent: ar[0] + s0 (T - T0); steepest: its chord's midpoint with slope s_k
    mid_T, mid_ar = 0.5 * (T[k] + T[k + 1]), 0.5 * (ar[k] + ar[k + 1])
    return float((mid_ar - slopes[k] * mid_T - ar[0] + slopes[0] * T[0]) / (slopes[0] - slopes[k]))


def default_run_onsets(holes, section: dict, fractions=ONSET_FRACTIONS) -> list[dict]:
    """Rows of the onset table from the default run alone: each ``onset_fraction`` and the
    extrapolated onset (the other temperatures as in the run).

    Parameters
    ----------
    holes : pandas.DataFrame
        The default run's holes.csv.
    section : dict
        Its ``membrane:`` section.
    fractions : sequence of float
        Values of ``onset_fraction``.

    Returns
    -------
    list of dict
        ``variant`` (the definition) and the four temperatures.
    """
    rows = [
        {"variant": f"default, onset_fraction {row.pop('onset_fraction'):g}", **row}
        for row in onset_by_fraction(holes, section, fractions)
    ]
    curve = aspect_heating_curve(holes, section.get("recovery_segment", "heat"))
    base = rows[0]
    onset = math.nan if curve is None else extrapolated_onset(*curve, base["most_open_C"])
    rows.append({**base, "variant": "default, extrapolated onset", "onset_C": onset})
    return rows
