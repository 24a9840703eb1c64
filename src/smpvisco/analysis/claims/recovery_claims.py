"""Numbers behind the paper's shape-memory claims 4-7, from in-memory simulation results.

Pure functions of frames (one row per time step, columns of ``smpvisco.mechanics.uniaxial``:
``time_s, temperature_C, strain, segment, segment_kind``), metrics dicts
(``smpvisco.analysis.claims.recovery.recovery_metrics``) and Fig. 4b snapshots. They return
numbers and booleans; verdicts are the report's business.

Gap between two runs of one protocol (identified model vs virtual experiment, coarse vs fine
steps, N terms vs a reference): on the union t_k of both time grids within their common span,

    gap = max_k |eps_a(t_k) - eps_b(t_k)|,        eps linear between the steps of each run.

Claim 4 (Fig. 4a): the activation temperature T_act(Td), the temperature at which the
recovery ratio R = (eps_fixed - eps) / eps_fixed first reaches the smallest configured level
(10 %), rises with the programming temperature Td.

Claim 5 (Fig. 4b): with w_i = s_i / sum s the normalised branch stresses at the end of
cooling and x_i = log10 tau_i, and likewise g_i = G_i / sum G for the spectrum,

    centroid  m = sum w_i x_i,     width  sd = sqrt(sum w_i (x_i - m)^2),
    interdecile width = x at cumulative weight 0.9 minus x at 0.1 (cells of width dx_i),
    peak      vertex of the parabola through ln w at the largest w_i and its neighbours
              (exact for a log-normal distribution; the grid point when a neighbour is <= 0).

The distribution peaks at smaller tau for lower Td, and is narrower than the spectrum.

Claim 6 (Fig. 5): at each hold after unloading, R at the end of the hold and the recovery
gained during it (> 0, slow continued recovery), with R < 1 before the last hold, and the
mean rate dR/dt in the hold below that of the heating ramp before it.

Claim 7 (Fig. 6): for two dual-programmed runs a, b compared on a measure y (strain,
recovered strain eps_start - eps, or R) during the final heating, the separation temperature
(first T with |y_a - y_b| > threshold) and the merge temperature (first T after which
|y_a - y_b| stays within the threshold), ``smpvisco.analysis.claims.recovery``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from smpvisco.analysis.claims.recovery import (
    heating_curve,
    merge_temperature,
    recovery_metrics,
    recovery_phase,
    separation_temperature,
)
from smpvisco.core.errors import InputError

LEVEL_KEY = "T_recovery_{pct}_C"


def level_key(level: float) -> str:
    """Key of recovery_metrics for the temperature at recovery ratio ``level``."""
    return LEVEL_KEY.format(pct=int(round(100 * level)))


# --------------------------------------------------------------------------- run comparisons


def _times_and(frame: pd.DataFrame, column: str):
    t = frame["time_s"].to_numpy(float)
    y = frame[column].to_numpy(float)
    if t.size < 2 or np.any(np.diff(t) < 0):
        raise InputError("simulation frame", "time must be non-decreasing with >= 2 rows", "time_s")
    return t, y


def strain_gap(frame_a: pd.DataFrame, frame_b: pd.DataFrame, column: str = "strain") -> float:
    """max |y_a - y_b| on the union of both time grids within their common span."""
    ta, ya = _times_and(frame_a, column)
    tb, yb = _times_and(frame_b, column)
    lo, hi = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    if hi < lo:
        raise InputError("simulation frame", "the two runs share no time span", "time_s")
    t = np.union1d(ta, tb)
    t = t[(t >= lo) & (t <= hi)]
    return float(np.max(np.abs(np.interp(t, ta, ya) - np.interp(t, tb, yb))))


def run_comparison(
    frame_a: pd.DataFrame,
    frame_b: pd.DataFrame,
    metrics_a: dict,
    metrics_b: dict,
    levels=(0.1, 0.5, 0.9),
    unload_segment: str = "unload",
) -> dict:
    """Gap over the whole run and over the free recovery, and the shift of T_10, T_50, T_90
    (a minus b)."""
    out = {
        "max_abs_strain_difference": strain_gap(frame_a, frame_b),
        "max_abs_strain_difference_recovery": strain_gap(
            recovery_phase(frame_a, unload_segment), recovery_phase(frame_b, unload_segment)
        ),
    }
    for level in levels:
        key = level_key(level)
        out[f"delta_{key}"] = float(metrics_a[key] - metrics_b[key])
    return out


def run_metrics(
    result,
    fine=None,
    unload_segment: str = "unload",
    levels=(0.1, 0.5, 0.9),
    smoothing_C: float = 3.0,
    fine_step_factor: float | None = None,
) -> dict:
    """Recovery metrics and counters of one run (a ``UniaxialResult``) and, with ``fine``
    (the same protocol with smaller steps), the time-step convergence of the run."""
    metrics = recovery_metrics(result.frame, unload_segment, levels, smoothing_C)
    metrics.update(
        {
            "n_steps": int(result.n_steps),
            "n_evaluations": int(result.n_evaluations),
            "n_rejected": int(result.n_rejected),
            "wall_time_s": float(result.wall_time_s),
        }
    )
    if fine is not None:
        fine_metrics = recovery_metrics(fine.frame, unload_segment, levels, smoothing_C)
        convergence = run_comparison(
            result.frame, fine.frame, metrics, fine_metrics, levels, unload_segment
        )
        convergence.update(
            {
                "step_factor_fine": fine_step_factor,
                "n_steps_fine": int(fine.n_steps),
                "wall_time_fine_s": float(fine.wall_time_s),
            }
        )
        metrics["convergence"] = convergence
    return metrics


def n_study_summary(table: pd.DataFrame, reference: str) -> dict:
    """Per number of Prony terms: the largest gap and the largest |shift of T_x| over the
    cases of an N-study table (columns of :func:`run_comparison`, ``n_terms_requested``)."""
    out = {"reference": reference, "cases": sorted(table["case"].unique().tolist())}
    delta = [c for c in table.columns if c.startswith("delta_T")]
    for n, part in table.groupby("n_terms_requested"):
        out[f"max_abs_strain_difference_N{n}"] = float(part["max_abs_strain_difference"].max())
        out[f"max_abs_delta_T_C_N{n}"] = float(part[delta].abs().to_numpy().max())
    return out


# --------------------------------------------------------------------------- claim 4


def _strictly_increasing(values) -> bool:
    values = np.asarray(values, float)
    return bool(np.all(np.isfinite(values)) and np.all(np.diff(values) > 0))


def activation_order(activation_by_Td: dict) -> dict:
    """Claim 4: activation temperatures keyed by programming temperature, sorted by Td."""
    Td = sorted(activation_by_Td)
    T_act = [float(activation_by_Td[t]) for t in Td]
    return {
        "programming_C": [float(t) for t in Td],
        "activation_C": T_act,
        "increases_with_programming": _strictly_increasing(T_act),
    }


# --------------------------------------------------------------------------- claim 5


def _cell_edges(x):
    """Edges of cells centred on the (monotone) grid x; the end cells mirror their neighbour."""
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])


def _quantile(x, w, q):
    """x at cumulative weight q, the weight of each point spread evenly over its cell."""
    order = np.argsort(x)
    x, w = x[order], w[order]
    edges = _cell_edges(x)
    cumulative = np.concatenate([[0.0], np.cumsum(w)])
    return float(np.interp(q, cumulative, edges))


def distribution_shape(log10_tau, weights) -> dict:
    """Peak, centroid, standard deviation and interdecile width of a distribution over
    log10 tau. Negative weights (none expected) are clipped to zero."""
    x = np.asarray(log10_tau, float)
    w = np.clip(np.asarray(weights, float), 0.0, None)
    if x.shape != w.shape or x.size < 3:
        raise InputError("distribution", "need >= 3 points with one weight each", "weights")
    total = w.sum()
    if not total > 0:
        raise InputError("distribution", "weights sum to zero", "weights")
    w = w / total
    j = int(np.argmax(w))
    peak = float(x[j])
    if 0 < j < x.size - 1 and w[j - 1] > 0 and w[j + 1] > 0:
        # parabola through (x, ln w) at j-1, j, j+1: exact for a log-normal shape
        xs, ys = x[j - 1 : j + 2], np.log(w[j - 1 : j + 2])
        a, b, _ = np.polyfit(xs - x[j], ys, 2)
        if a < 0:
            peak = float(x[j] - b / (2 * a))
    centroid = float(np.sum(w * x))
    return {
        "peak_log10_tau": peak,
        "peak_log10_tau_grid": float(x[j]),
        "centroid_log10_tau": centroid,
        "sd_decades": float(np.sqrt(np.sum(w * (x - centroid) ** 2))),
        "interdecile_decades": _quantile(x, w, 0.9) - _quantile(x, w, 0.1),
    }


def stress_distribution_claim(distributions: dict, spectrum_tau, spectrum_G) -> dict:
    """Claim 5. ``distributions``: programming temperature -> (tau_i, branch stress_i)."""
    spectrum = distribution_shape(np.log10(spectrum_tau), spectrum_G)
    Td = sorted(distributions)
    shapes = {}
    for t in Td:
        tau, stress = distributions[t]
        shapes[t] = distribution_shape(np.log10(tau), stress)
    out = {
        "programming_C": [float(t) for t in Td],
        "spectrum": spectrum,
        "per_programming": {f"{t:g}": shapes[t] for t in Td},
    }
    for key in ("peak_log10_tau", "centroid_log10_tau"):
        out[f"{key}_increases_with_programming"] = _strictly_increasing(
            [shapes[t][key] for t in Td]
        )
    for key in ("sd_decades", "interdecile_decades"):
        out[f"narrower_than_spectrum_{key}"] = bool(all(shapes[t][key] < spectrum[key] for t in Td))
    return out


# --------------------------------------------------------------------------- claim 6


def multi_stage_claim(frame: pd.DataFrame, unload_segment: str = "unload") -> dict:
    """Claim 6: recovery at the end of each hold after unloading and the recovery gained
    during it; the mean rate in the hold against that of the heating ramp just before."""
    phase = recovery_phase(frame, unload_segment)
    eps_fixed = float(phase["strain"].iloc[0])
    if eps_fixed == 0:
        raise InputError("simulation frame", "no strain fixed at the end of unloading", "strain")
    R = (eps_fixed - phase["strain"].to_numpy(float)) / eps_fixed
    t = phase["time_s"].to_numpy(float)
    names = phase["segment"].to_numpy()
    kinds = phase["segment_kind"].to_numpy()
    segments = [n for n in pd.unique(names) if n != unload_segment]
    bounds = {}
    for name in segments:
        i = np.nonzero(names == name)[0]
        # each segment starts from the last row of the segment before it
        bounds[name] = (i[0] - 1, i[-1], kinds[i[0]])
    holds = []
    previous = None
    for name in segments:
        start, end, kind = bounds[name]
        gained = float(R[end] - R[start])
        rate = gained / (t[end] - t[start]) if t[end] > t[start] else float("nan")
        if kind == "hold":
            ramp_rate = previous[1] if previous and previous[0] == "temperature_ramp" else None
            holds.append(
                {
                    "segment": str(name),
                    "temperature_C": float(phase["temperature_C"].iloc[end]),
                    "recovery_end": float(R[end]),
                    "recovery_during_hold": gained,
                    "rate_in_hold_per_s": rate,
                    "rate_in_preceding_ramp_per_s": ramp_rate,
                }
            )
        previous = (kind, rate)
    if not holds:
        raise InputError("simulation frame", "no hold segment after unloading", "segment")
    ends = [h["recovery_end"] for h in holds]
    with_ramp = [h for h in holds if h["rate_in_preceding_ramp_per_s"] is not None]
    return {
        "holds": holds,
        "recovery_end": ends,
        "recovery_during_hold": [h["recovery_during_hold"] for h in holds],
        "all_holds_gain": bool(all(h["recovery_during_hold"] > 0 for h in holds)),
        "partial_before_last": bool(all(0 < r < 1 for r in ends[:-1])),
        "recovery_end_increases": _strictly_increasing(ends),
        "hold_rate_below_ramp_rate": bool(
            with_ramp
            and all(h["rate_in_hold_per_s"] < h["rate_in_preceding_ramp_per_s"] for h in with_ramp)
        ),
    }


# --------------------------------------------------------------------------- claim 7


def pair_comparison(
    curve_a: pd.DataFrame, curve_b: pd.DataFrame, threshold: float, column: str, grid_C=0.1
) -> dict:
    """Separation and merge temperature of two heating curves, and their largest difference."""
    Ta, ya = curve_a["temperature_C"].to_numpy(float), curve_a[column].to_numpy(float)
    Tb, yb = curve_b["temperature_C"].to_numpy(float), curve_b[column].to_numpy(float)
    lo, hi = max(Ta[0], Tb[0]), min(Ta[-1], Tb[-1])
    grid = np.arange(lo, hi + 0.5 * grid_C, grid_C)
    grid = grid[grid <= hi]
    diff = np.abs(np.interp(grid, Ta, ya) - np.interp(grid, Tb, yb))
    j = int(np.argmax(diff))
    return {
        "separation_C": separation_temperature(curve_a, curve_b, threshold, grid_C, column),
        "merge_C": merge_temperature(curve_a, curve_b, threshold, grid_C, column),
        "initial_difference": float(diff[0]),
        "max_difference": float(diff[j]),
        "T_max_difference_C": float(grid[j]),
    }


def _heating_only(curve: pd.DataFrame) -> pd.DataFrame:
    """Rows of a heating curve with strictly rising temperature (drops repeated end rows)."""
    T = curve["temperature_C"].to_numpy(float)
    keep = np.concatenate([[True], np.diff(T) > 0])
    return curve[keep].reset_index(drop=True)


def dual_claim(
    frames: dict,
    *,
    separation_pair,
    merge_pair,
    threshold: float,
    measures=("strain", "recovered_strain"),
    recovery_segment: str = "recover",
    paper_separation_C: float | None = None,
    paper_merge_C: float | None = None,
    reference_metrics: dict | None = None,
    levels=(0.1, 0.9),
) -> dict:
    """Claim 7 with every measure in ``measures``: the separation temperature of
    ``separation_pair`` and the merge temperature of ``merge_pair`` (both temperatures of both
    pairs are given). ``reference_metrics``: recovery metrics of the single-programming run the
    paper relates them to (separation ~ its activation, merge ~ its full recovery)."""
    curves = {
        case: _heating_only(heating_curve(frames[case], recovery_segment))
        for case in (*separation_pair, *merge_pair)
    }
    out = {
        "separation_pair": list(separation_pair),
        "merge_pair": list(merge_pair),
        "threshold": float(threshold),
        "paper_separation_C": paper_separation_C,
        "paper_merge_C": paper_merge_C,
    }
    if reference_metrics is not None:
        out["reference_activation_C"] = float(reference_metrics[level_key(min(levels))])
        out["reference_full_recovery_C"] = float(reference_metrics[level_key(max(levels))])
    for column in measures:
        sep = pair_comparison(*(curves[c] for c in separation_pair), threshold, column)
        mrg = pair_comparison(*(curves[c] for c in merge_pair), threshold, column)
        out[column] = {
            "separation_pair": sep,
            "merge_pair": mrg,
            "separation_C": sep["separation_C"],
            "merge_C": mrg["merge_C"],
            "separation_pair_coincides_at_first": bool(sep["initial_difference"] <= threshold),
            "separation_pair_separates": bool(np.isfinite(sep["separation_C"])),
            # "initially different, merged at 130": they part before they merge
            "merge_pair_differs_then_merges": bool(
                np.isfinite(mrg["separation_C"])
                and np.isfinite(mrg["merge_C"])
                and mrg["separation_C"] < mrg["merge_C"]
            ),
            "separation_below_merge": bool(sep["separation_C"] < mrg["merge_C"]),
        }
    return out


# --------------------------------------------------------------------------- everything


def evaluate_claims(
    frames: dict,
    metrics: dict,
    snapshots: dict,
    *,
    spectrum_tau,
    spectrum_G,
    programming: dict,
    multi_stage_case: str,
    dual: dict,
    activation_level: float,
    snapshot_segment: str = "cool",
    unload_segment: str = "unload",
) -> dict:
    """Claims 4-7 for one material. ``programming``: temperature-memory case -> Td;
    ``dual``: keyword arguments of :func:`dual_claim` except ``frames``."""
    key = level_key(activation_level)
    distributions = {
        Td: (
            np.asarray(snapshots[case][snapshot_segment]["tau_s"], float),
            np.asarray(snapshots[case][snapshot_segment]["branch_axial_stress_MPa"], float),
        )
        for case, Td in programming.items()
    }
    claim_4 = activation_order({Td: metrics[case][key] for case, Td in programming.items()})
    claim_4["level"] = float(activation_level)
    claim_4["cases"] = [c for c, _ in sorted(programming.items(), key=lambda item: item[1])]
    claim_4["T_recovery_50_C"] = [
        float(metrics[c].get(level_key(0.5), np.nan)) for c in claim_4["cases"]
    ]
    return {
        "claim_4": claim_4,
        "claim_5": stress_distribution_claim(distributions, spectrum_tau, spectrum_G),
        "claim_6": multi_stage_claim(frames[multi_stage_case], unload_segment),
        "claim_7": dual_claim(frames, **dual),
    }


def _finite_max(values) -> float:
    values = [abs(float(v)) for v in values if v is not None and np.isfinite(v)]
    return max(values) if values else float("nan")


def _worst_of_cases(values_by_case: dict) -> tuple[float, list[str]]:
    """Largest |value| over the cases, NaN when any case is not finite (a failed case must
    fail a gate that reads the worst case, not drop out of it), and the non-finite cases."""
    bad = [
        str(case) for case, v in values_by_case.items() if v is None or not np.isfinite(float(v))
    ]
    if bad or not values_by_case:
        return float("nan"), bad
    return max(abs(float(v)) for v in values_by_case.values()), []


def flat_metrics(claims: dict, gaps: dict, convergence: dict) -> dict:
    """The numbers the tolerance checks read, one level deep (keys without dots).

    A worst case over the cases (``gap_max_abs_strain_difference``, ``<label>_convergence_
    max_abs_strain_difference``) is NaN when any case is NaN, and ``<key>_non_finite_cases``
    then lists those cases.

    ``claims``: material label -> :func:`evaluate_claims` result (or None);
    ``gaps``: case -> :func:`run_comparison` of model against virtual experiment;
    ``convergence``: material label -> case -> the ``convergence`` block of :func:`run_metrics`.
    """
    out = {}
    for label, c in claims.items():
        if c is None:
            continue
        c4, c5, c6, c7 = (c[f"claim_{k}"] for k in (4, 5, 6, 7))
        for case, T in zip(c4["cases"], c4["activation_C"], strict=True):
            out[f"{label}_activation_{case}_C"] = T
        out[f"{label}_activation_increases"] = c4["increases_with_programming"]
        out[f"{label}_spectrum_sd_decades"] = c5["spectrum"]["sd_decades"]
        for Td, shape in c5["per_programming"].items():
            out[f"{label}_stress_peak_log10_tau_{Td}"] = shape["peak_log10_tau"]
            out[f"{label}_stress_sd_decades_{Td}"] = shape["sd_decades"]
        for hold in c6["holds"]:
            out[f"{label}_multi_stage_recovery_{hold['segment']}"] = hold["recovery_end"]
            out[f"{label}_multi_stage_gain_{hold['segment']}"] = hold["recovery_during_hold"]
        for measure, block in c7.items():
            if isinstance(block, dict) and "separation_C" in block:
                out[f"{label}_dual_separation_{measure}_C"] = block["separation_C"]
                out[f"{label}_dual_merge_{measure}_C"] = block["merge_C"]
    for case, g in gaps.items():
        for key, value in g.items():
            out[f"gap_{case}_{key}"] = value
    non_finite = {}
    if gaps:
        key = "gap_max_abs_strain_difference"
        out[key], non_finite[key] = _worst_of_cases(
            {case: g["max_abs_strain_difference"] for case, g in gaps.items()}
        )
    for label, per_case in convergence.items():
        for case, conv in per_case.items():
            out[f"{label}_convergence_{case}_max_abs_strain_difference"] = conv[
                "max_abs_strain_difference"
            ]
        key = f"{label}_convergence_max_abs_strain_difference"
        out[key], non_finite[key] = _worst_of_cases(
            {case: conv["max_abs_strain_difference"] for case, conv in per_case.items()}
        )
        out[f"{label}_convergence_max_abs_delta_T_C"] = _finite_max(
            v for conv in per_case.values() for k, v in conv.items() if k.startswith("delta_T")
        )
    flat = {k: (bool(v) if isinstance(v, bool | np.bool_) else float(v)) for k, v in out.items()}
    # read by the tolerance checks to name the cases behind a NaN worst case
    flat.update({f"{k}_non_finite_cases": cases for k, cases in non_finite.items() if cases})
    return flat
