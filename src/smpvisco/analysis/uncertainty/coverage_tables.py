"""Coverage tables over the realisations: one row per quantity, band kind and level.

Notes
-----
With one truth the card's deterministic error is the same in every realisation. Where it
is large against the noise (:data:`smpvisco.analysis.uncertainty.coverage_statistics.
BIAS_DOMINATED_SD`), the total band is a deterministic bound on it, and whether the band
contains the truth is decided by whether the bound holds, nearly alike in every
realisation: a coverage of such a row would be the fraction of points where the bound
happens to hold, not a frequency. Those rows report the bound instead
(:func:`bound_columns`: in how many realisations it holds, how tight it is, its smallest
margin). Over an ensemble of truths the fraction of realisations whose band contains the
truth is a coverage again. :func:`dispersion_table` compares the spread of the estimates
across realisations with the replicates' spread within them.
"""

from __future__ import annotations

import numpy as np

from smpvisco.analysis.uncertainty.coverage_statistics import (
    BIAS_DOMINATED_SD,
    bias_in_noise_sds,
    calibrated_percentile_coverage,
    clopper_pearson,
    realisation_bootstrap_interval,
    rms_spread_of_normal_draws,
    verdict,
)
from smpvisco.core.errors import InputError


def _hits(realisations: list[dict], key: str, kind: str) -> np.ndarray:
    """Realisations x points: 1 covered, 0 not, NaN left out (zero-width band)."""
    return np.array(
        [[np.nan if h is None else float(h) for h in r["covered"][key][kind]] for r in realisations]
    )


def coverage_row(hits: np.ndarray, pct: int) -> dict:
    """Coverage of one quantity and band kind from its realisations x points judgements.

    Parameters
    ----------
    hits : ndarray
        :func:`_hits`.
    pct : int
        Nominal level in percent.

    Returns
    -------
    dict
        ``coverage_mean`` / ``_min`` / ``_max`` over the points; ``covered`` (realisations
        covering, summed over the points' fractions for a curve: K times the mean),
        ``interval_lo`` / ``interval_hi`` (95 %), ``interval_method`` (``Clopper-Pearson``
        for one point, ``bootstrap over realisations`` for a curve) and ``verdict``.
    """
    judged = ~np.all(np.isnan(hits), axis=0)
    hits = hits[:, judged]
    per_point = np.nanmean(hits, axis=0)
    per_realisation = np.nanmean(hits, axis=1)
    mean = float(per_point.mean())
    if hits.shape[1] == 1:
        covered = int(np.nansum(hits))
        interval = clopper_pearson(covered, int(np.sum(np.isfinite(hits))))
        method = "Clopper-Pearson"
    else:
        covered = float(np.sum(per_realisation))
        interval = realisation_bootstrap_interval(per_realisation)
        method = "bootstrap over realisations"
    return {
        "coverage_mean": mean,
        "coverage_min": float(per_point.min()),
        "coverage_max": float(per_point.max()),
        "points": int(per_point.size),
        "covered": covered,
        "interval_lo": interval[0],
        "interval_hi": interval[1],
        "interval_method": method,
        "verdict": verdict(mean, interval, pct),
    }


def _strip_case(key: str) -> str | None:
    return key.split(":", 1)[1] if ":" in key else None


def _errors(realisations: list[dict], key: str) -> np.ndarray:
    """Realisations x points: the card's estimate - truth."""
    case = _strip_case(key)
    if case is None:
        return np.array([r["point_error"][key] for r in realisations], dtype=float)
    return np.array(
        [[r["strip_values"][case]["card"] - r["strip_values"][case]["truth"]] for r in realisations]
    )


def _total_errors(realisations: list[dict], key: str, points: int) -> np.ndarray:
    """Realisations x points: the total band's widening (NaN in records without it)."""
    case = _strip_case(key)
    rows = []
    for r in realisations:
        if case is None:
            rows.append(r.get("total_error", {}).get(key, [np.nan] * points))
            continue
        v = r["strip_values"][case]
        widen = max(abs(v["card"] - v[name]) for name in ("refined", "least_squares"))
        rows.append([v.get("total_error", widen)])
    return np.array(rows, dtype=float)


def _margins(realisations: list[dict], key: str, kind: str, points: int) -> np.ndarray:
    """Realisations x points: :func:`band_margins` (NaN: left out, or not recorded)."""
    rows = [r.get("margin", {}).get(key, {}).get(kind, [None] * points) for r in realisations]
    return np.array([[np.nan if m is None else m for m in row] for row in rows], dtype=float)


def bound_columns(hits, errors, total_error, margins, bias_dominated) -> dict:
    """How a total band bounds a deterministic error at its bias-dominated points.

    Parameters
    ----------
    hits, errors, total_error, margins : ndarray
        Realisations x points (judged points only): covered (1/0), card - truth, the total
        band's widening, :func:`band_margins` of the total band.
    bias_dominated : ndarray of bool
        Per point (:data:`BIAS_DOMINATED_SD`).

    Returns
    -------
    dict
        ``bound_holds`` (realisations whose total band contains the truth: the count for
        one point, K times the mean fraction over the bias-dominated points for a curve),
        ``bound_holds_everywhere`` (realisations in which it holds at every bias-dominated
        point), ``tightness_median`` (median of |card - truth| / total_error: 1 is a bound
        as tight as it can be without the noise band, above 1 the noise band has to make
        up the rest) and ``margin_min`` (smallest margin, in the quantity's units; < 0:
        the bound failed by that much). NaN without bias-dominated points.
    """
    b = np.asarray(bias_dominated, dtype=bool)
    if not b.any():
        return dict.fromkeys(
            ("bound_holds", "bound_holds_everywhere", "tightness_median", "margin_min"), np.nan
        )
    h = hits[:, b]
    holds = np.nansum(np.nanmean(h, axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(errors[:, b]) / np.where(total_error[:, b] > 0, total_error[:, b], np.nan)
    finite = ratio[np.isfinite(ratio)]
    margin = margins[:, b][np.isfinite(margins[:, b])]
    return {
        "bound_holds": int(holds) if b.sum() == 1 else float(holds),
        "bound_holds_everywhere": int(np.sum(np.all(h == 1, axis=1))),
        "tightness_median": float(np.median(finite)) if finite.size else np.nan,
        "margin_min": float(margin.min()) if margin.size else np.nan,
    }


def bound_verdict(columns: dict, K: int, points: int) -> str:
    """``bound holds in k/K (tightness x)``: the verdict of a bias-dominated total band.

    Parameters
    ----------
    columns : dict
        :func:`bound_columns`.
    K, points : int
        Realisations; bias-dominated points of the row.

    Returns
    -------
    str
    """
    tight = columns["tightness_median"]
    if points == 1:
        return f"bound holds in {columns['bound_holds']}/{K} (tightness {tight:.2f})"
    return (
        f"bound holds in {columns['bound_holds']:.1f}/{K} (tightness {tight:.2f}; at all "
        f"{points} bias-dominated points in {columns['bound_holds_everywhere']}/{K})"
    )


NO_BOUND_VERDICT = "bias-dominated: a noise band carries no bound (not a coverage)"


def regime_columns(realisations: list[dict], key: str, kind: str, hits: np.ndarray) -> dict:
    """The regime of a row and, for a total band, its bound columns (:func:`bound_columns`).

    ``regime`` is ``bias-dominated`` when more than half the judged points are; the
    coverage of the noise-dominated points alone is ``noise_dominated_coverage``.

    Parameters
    ----------
    realisations : list of dict
        Judged :func:`smpvisco.analysis.uncertainty.coverage_realisations.realisation` results.
    key, kind : str
        Quantity and band (``noise_90``, ``total_90``, ...).
    hits : ndarray
        :func:`_hits` of that quantity and band.

    Returns
    -------
    dict
        ``truths``, ``bias_sd_median``, ``bias_dominated_points``, ``regime``,
        ``noise_dominated_coverage`` and the :func:`bound_columns` (NaN for a noise band).
    """
    errors = _errors(realisations, key)
    judged = ~np.all(np.isnan(hits), axis=0)
    bias = bias_in_noise_sds(errors)[judged]
    dominated = bias > BIAS_DOMINATED_SD
    hits = hits[:, judged]
    noise_points = ~dominated
    out = {
        "truths": realisations[0].get("truths", "fixed"),
        "bias_sd_median": float(np.nanmedian(bias)) if np.isfinite(bias).any() else np.nan,
        "bias_dominated_points": int(dominated.sum()),
        "regime": "bias-dominated" if dominated.sum() > 0.5 * judged.sum() else "noise-dominated",
        "noise_dominated_coverage": (
            float(np.nanmean(hits[:, noise_points])) if noise_points.any() else np.nan
        ),
    }
    if kind.startswith("total"):
        points = errors.shape[1]
        total = _total_errors(realisations, key, points)[:, judged]
        margins = _margins(realisations, key, kind, points)[:, judged]
        out.update(bound_columns(hits, errors[:, judged], total, margins, dominated))
    else:
        out.update(
            dict.fromkeys(
                ("bound_holds", "bound_holds_everywhere", "tightness_median", "margin_min"),
                np.nan,
            )
        )
    return out


def _band_replicates(realisation: dict, key: str) -> int:
    """Replicates behind the noise band of ``key``: R, or the strip runs' replicates."""
    if ":" in key:
        case = key.split(":", 1)[1]
        return len(realisation["strip_values"][case]["replicates"])
    return int(realisation["replicates"])


def coverage_table(realisations: list[dict]) -> list[dict]:
    """Coverage per quantity, band kind and level (:func:`coverage_row`; points left out
    by :func:`judge` do not count), with ``band_replicates`` (draws behind the noise band)
    and ``calibrated_noise_coverage`` (:func:`calibrated_percentile_coverage`: what a
    perfectly calibrated noise band of that many draws covers; the total bands of the
    card's quantities are bounds on a deterministic error and have no such reference).

    Parameters
    ----------
    realisations : list of dict
        :func:`realisation` results.

    Each row also says what it measures (:func:`regime_columns`): ``truths`` (fixed or
    ensemble), ``bias_sd_median`` and ``bias_dominated_points`` (points whose card error
    exceeds :data:`BIAS_DOMINATED_SD` noise SDs), ``regime``, ``noise_dominated_coverage``,
    and for the total bands the bound columns (:func:`bound_columns`). In a fixed-truth
    study the verdict of a bias-dominated row is the bound's (:func:`bound_verdict`), or
    :data:`NO_BOUND_VERDICT` for its noise band; every other row keeps the coverage
    verdict (:func:`verdict`), as does every row of an ensemble of truths, where the
    card's error varies from one realisation to the next.

    Returns
    -------
    list of dict
        One row per quantity and band (``noise_90``, ``total_90``, ...), with ``K`` (the
        judged realisations), ``R`` and ``failed`` (realisations of an ensemble whose
        identification stopped: :func:`identified`).
    """
    judged = identified(realisations)
    failed = len(realisations) - len(judged)
    realisations = judged
    rows = []
    first = realisations[0]["covered"]
    expected = {}
    for key, kinds in first.items():
        n = _band_replicates(realisations[0], key)
        for kind in kinds:
            pct = int(kind.rsplit("_", 1)[1])
            if (n, pct) not in expected:
                expected[n, pct] = calibrated_percentile_coverage(n, pct / 100.0)
            hits = _hits(realisations, key, kind)
            row = {
                "quantity": key,
                "band": kind,
                "K": len(realisations),
                "R": realisations[0]["replicates"],
                "failed": failed,
                **coverage_row(hits, pct),
                "band_replicates": n,
                "calibrated_noise_coverage": expected[n, pct],
                **regime_columns(realisations, key, kind, hits),
            }
            row["verdict"] = _row_verdict(row)
            rows.append(row)
    return rows


def identified(realisations: list[dict]) -> list[dict]:
    """The realisations that were judged: without ``failed`` (:func:`realisation`).

    Parameters
    ----------
    realisations : list of dict

    Returns
    -------
    list of dict
        An ``InputError`` when none was (the study measured nothing).
    """
    judged = [r for r in realisations if "failed" not in r]
    if not judged:
        raise InputError(
            "coverage",
            f"the identification stopped on all {len(realisations)} realisations; the first: "
            + str(realisations[0]["failed"]),
        )
    return judged


def _row_verdict(row: dict) -> str:
    """A coverage verdict, except for a bias-dominated row of one fixed truth, whose
    judgements are a bound that holds or fails (:data:`BIAS_DOMINATED_SD`)."""
    if row["truths"] != "fixed" or row["regime"] != "bias-dominated":
        return row["verdict"]
    if not row["band"].startswith("total"):
        return NO_BOUND_VERDICT
    return bound_verdict(row, row["K"], row["bias_dominated_points"])


def coverage_metrics(rows: list[dict]) -> dict:
    """Flat metrics for the checks and the report: ``<quantity>_<band>_mean`` / ``_min``
    and the interval ``_lo`` / ``_hi`` of each coverage; ``<quantity>_bias_dominated_points``
    and, where a total band has bias-dominated points, ``<quantity>_<band>_bound_holds``,
    ``_bound_holds_everywhere``, ``_tightness_median``, ``_margin_min``."""
    out = {"K": rows[0]["K"], "R": rows[0]["R"], "failed": rows[0].get("failed", 0)}
    for row in rows:
        name = f"{row['quantity']}_{row['band']}"
        out[f"{name}_mean"] = row["coverage_mean"]
        out[f"{name}_min"] = row["coverage_min"]
        out[f"{name}_lo"] = row["interval_lo"]
        out[f"{name}_hi"] = row["interval_hi"]
        if "bias_dominated_points" not in row:
            continue
        out[f"{row['quantity']}_bias_dominated_points"] = row["bias_dominated_points"]
        for column in ("bound_holds", "bound_holds_everywhere", "tightness_median", "margin_min"):
            value = row.get(column)
            if value is not None and np.isfinite(value):
                out[f"{name}_{column}"] = value
    return out


def _rms(values, axis=0) -> np.ndarray:
    return np.sqrt(np.mean(np.square(values), axis=axis))


def _ratio_summary(across: np.ndarray, within: np.ndarray) -> dict:
    ratio = across / within
    ratio = ratio[np.isfinite(ratio)]
    return {
        "across_sd_median": float(np.nanmedian(across)),
        "within_sd_median": float(np.nanmedian(within)),
        "ratio_median": float(np.median(ratio)),
        "ratio_min": float(np.min(ratio)),
        "ratio_max": float(np.max(ratio)),
    }


def dispersion_table(realisations: list[dict]) -> list[dict]:
    """Is the bootstrap's noise spread the spread of the estimate over realisations?

    The direct test of the noise model: per grid point, the standard deviation over the K
    realisations of the card's estimate (the truth is the same in each, so this is the
    estimate's noise spread) against the bootstrap's own spread within one, pooled as the
    root mean square over realisations (the estimate's variance is the mean of the local
    variances, which differ between realisations): the 90 % half-width for the curves and
    shift factors, the replicates' standard deviation for the temperatures of the strip
    runs, each divided by its RMS for normal draws of that size
    (:func:`rms_spread_of_normal_draws`), so that both are noise SDs. A ratio near 1
    says the replicates reproduce the noise; above 1, the bootstrap is under-dispersed. With
    K realisations the across-realisation SD has a relative standard error of about
    1 / sqrt(2 (K - 1)).

    Realisations recorded as ``failed`` are left out (:func:`identified`). Over an
    ensemble of truths the SD over realisations includes the truths' spread, and the
    ratio is no test of the noise model.

    Parameters
    ----------
    realisations : list of dict
        :func:`realisation` results.

    Returns
    -------
    list of dict
        Per quantity: ``across_sd_median``, ``within_sd_median`` (the two SDs, medians over
        the points),
        ``ratio_median``, ``ratio_min``, ``ratio_max`` (across / within per point),
        ``bias_median`` (median over the points of |mean error| / across SD: the card's
        deterministic error in units of its noise), ``points``, ``K``.
    """
    realisations = identified(realisations)
    rows = []
    K = len(realisations)
    for key in realisations[0]["point_error"]:
        error = np.array([r["point_error"][key] for r in realisations], dtype=float)
        half = np.array([r["band_halfwidth_90"][key] for r in realisations], dtype=float)
        scale = rms_spread_of_normal_draws(realisations[0]["replicates"], "halfwidth_90")
        within = _rms(half) / scale
        across = np.std(error, axis=0, ddof=1)
        keep = within > 0  # the reference segment's shift factor: zero by construction
        rows.append(
            {
                "quantity": key,
                "K": K,
                "points": int(np.sum(keep)),
                **_ratio_summary(across[keep], within[keep]),
                "bias_median": float(np.median(np.abs(error.mean(axis=0)[keep]) / across[keep])),
            }
        )
    for case in realisations[0].get("strip_values") or {}:
        values = [r["strip_values"][case] for r in realisations]
        card = np.array([v["card"] - v["truth"] for v in values])
        within = np.array([np.std(v["replicates"], ddof=1) for v in values])
        within = _rms(within) / rms_spread_of_normal_draws(len(values[0]["replicates"]), "sd")
        across = np.std(card, ddof=1)
        rows.append(
            {
                "quantity": f"strip:{case}",
                "K": K,
                "points": 1,
                **_ratio_summary(np.array([across]), np.array([within])),
                "bias_median": float(abs(card.mean()) / across),
            }
        )
    return rows
