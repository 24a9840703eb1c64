"""Do the bootstrap bands mean what they say? Coverage on virtual specimens with known truth.

One realisation: new raw data of the same truth with another noise seed, the identification
chain on them, R bootstrap replicates, the bands, and for each predicted quantity whether
the band contains the truth. Over K realisations, the fraction of realisations whose band
contains the truth is the coverage; a 90 % band should cover about 90 % of the time.

Truth conventions as in ``smpvisco.analysis.evaluation``: the recovered log10 a(T) estimates
log10 a_truth(T) - log10 a_truth(T_ref); E(t) and E' are the truth at T_ref and at T.

Two bands are judged (``smpvisco.analysis.bootstrap``): ``noise``, the percentile band of
the replicates, and ``total``, the noise band widened by the card's discretisation error
estimated against a refined card or its model-form error estimated against the
least-squares card, whichever is larger. A point whose band has zero width by construction (the
reference segment's shift factor, 0 in every replicate) is left out of the coverage.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from smpvisco.analysis import bootstrap as bs
from smpvisco.core.errors import InputError
from smpvisco.identification.chain import identify, least_squares_route, master_curve_arrays
from smpvisco.identification.ingest import load_dataset
from smpvisco.synthetic import virtual


def realisation_seeds(coverage: dict, k: int) -> tuple[int, int]:
    """Noise seed of realisation ``k``'s raw data and seed of its bootstrap replicates.

    Both change with k. A bootstrap seed shared by all realisations would give every
    realisation the same R standard normal draws (only scaled by its own noise): the
    realisations' bands would share one sampling error of R draws, their judgements would
    not be independent, and the study would measure those particular draws (replicate
    deviations of T10 correlated 0.96 / 0.74 / 0.31 across realisations at Td = 155 / 120
    / 85 degC before this; docs/uncertainty.md).

    Parameters
    ----------
    coverage : dict
        The ``uncertainty.coverage`` section (``seed``, ``bootstrap_seed``).
    k : int
        Realisation index.

    Returns
    -------
    tuple of int
        ``seed + k`` and ``bootstrap_seed + k`` (replicate r of realisation k draws from
        ``default_rng([bootstrap_seed + k, r])``).
    """
    return int(coverage["seed"]) + int(k), int(coverage["bootstrap_seed"]) + int(k)


def truth_values(spec, grid: bs.PredictionGrid, temperatures_segments, T_ref) -> dict:
    """The truth of each banded quantity on the prediction grid."""
    offset = float(spec.shift.log10a(T_ref))
    omega = 2.0 * np.pi * grid.frequency_hz
    storage, loss = virtual.dynamic_moduli(spec, omega, grid.temperatures_C)
    t = 10.0**grid.log10_t
    return {
        "log10_aT": np.asarray(spec.shift.log10a(np.asarray(temperatures_segments))) - offset,
        "log10_E": np.log10(virtual.relaxation_modulus(spec, t, T=T_ref)),
        "storage_MPa": np.asarray(storage),
        "tan_delta": np.asarray(loss) / np.asarray(storage),
    }


def _inside(lo, hi, truth) -> list[bool]:
    lo, hi, truth = (np.asarray(v, dtype=float) for v in (lo, hi, truth))
    return ((lo <= truth) & (truth <= hi)).tolist()


def judge(band: dict, truth: dict, levels) -> dict:
    """Per quantity, band kind and level: is the truth inside (per point; None if the band
    has zero width by construction)?"""
    out = {}
    for key, values in truth.items():
        values = np.asarray(values, dtype=float)
        entry = {}
        for level in levels:
            pct = int(round(100 * level))
            for kind, prefix in (("noise", ""), ("total", "total_")):
                lo = np.asarray(band[key][f"{prefix}lo_{pct}"], dtype=float)
                hi = np.asarray(band[key][f"{prefix}hi_{pct}"], dtype=float)
                inside = (lo <= values) & (values <= hi)
                entry[f"{kind}_{pct}"] = [
                    None if width == 0 else bool(hit)
                    for hit, width in zip(inside, hi - lo, strict=True)
                ]
        out[key] = entry
    return out


def _grid(spec, base, config: dict) -> bs.PredictionGrid:
    """E(t) on 21 times over the realisation's master curve; the DMA section's sweep."""
    log10_t_master, _ = master_curve_arrays(base)
    # a null dma range takes the data's span, here the set points: the measured segment
    # temperatures scatter by mK about them and would move the span's rounding by one dT
    # cell from one realisation to the next, and coverage needs the same grid in each
    return bs.PredictionGrid.on_times(
        config,
        bs.reduced_times((log10_t_master.min(), log10_t_master.max()), points=21),
        data_temperatures_C=np.asarray(spec.protocol.temperatures, dtype=float),
    )


def _references(base, config: dict, refined_terms_factor: int) -> bs.ReferenceCards:
    """The reference cards of the configured route on the realisation's master curve."""
    master = (*master_curve_arrays(base), base.shift.shift_function, base.poly)
    return bs.reference_cards(
        master,
        config,
        refined_terms_factor,
        least_squares=least_squares_route(config),
        n_terms_grid=base.n_terms_grid,
    )


def _strip_reference_cards(references: bs.ReferenceCards) -> dict:
    """The staircase's two references, which the strips' total bands need."""
    if references.model_form is None:
        raise InputError(
            "config.yaml:uncertainty.coverage.strip_replicates",
            "the strips' total bands need the staircase card's references: "
            "set it to 0 for a least-squares card",
        )
    return {"refined": references.refined, "least_squares": references.model_form}


def realisation(
    truth_yaml,
    config: dict,
    seed: int,
    *,
    replicates: int,
    bootstrap_seed: int,
    refined_terms_factor: int = 4,
    strips: dict | None = None,
):
    """One coverage realisation (module docstring); returns a JSON-ready dict.

    Parameters
    ----------
    truth_yaml, config
        The virtual specimen's truth file; the workflow config (dataset, ingest,
        mastercurve, spectrum, prony, dma).
    seed, replicates, bootstrap_seed : int
        Noise seed of the realisation's raw data; bootstrap replicates R; their seed (its
        own for each realisation: :func:`realisation_seeds`).
    refined_terms_factor : int
        Terms of the refined card per configured term (discretisation error).
    strips : dict, optional
        When given, also the activation temperatures of the temperature-memory cases
        (:func:`strip_coverage`).

    Returns
    -------
    dict
        ``covered`` (per quantity, band kind and level, per point), the grid and the bands.
    """
    spec = virtual.load_truth(truth_yaml)
    with tempfile.TemporaryDirectory(prefix="smpvisco-coverage-") as tmp:
        virtual.generate(truth_yaml, tmp, seed=seed)
        options = {**config["dataset"], **config["ingest"]}
        segments, report = load_dataset(Path(tmp) / "relaxation", "segments", options)
    base = identify(segments, config, source=f"realisation {seed}")
    grid = _grid(spec, base, config)
    point = bs.predictions(base, grid)
    draws = bs.run_replicates(
        segments, report, config, grid.log10_t, range(replicates), seed=bootstrap_seed
    )
    draws = [bs.with_sweep(d, grid) for d in draws]
    levels = (0.9, 0.95)
    references = _references(base, config, refined_terms_factor)
    errors = references.errors(base.series, grid)
    band = bs.with_total_bands(
        bs.bands(draws, levels), errors["discretisation"], errors.get("model_form")
    )
    truth = truth_values(spec, grid, point["temperature_C"], config["mastercurve"]["T_ref"])
    covered = judge(band, truth, levels)
    strip_values = {}
    if strips:
        cards = _strip_reference_cards(references)
        judged = strip_coverage(spec, base, cards, draws, {**strips, "levels": levels})
        covered.update(judged["covered"])
        strip_values = judged["values"]
    return {
        "seed": int(seed),
        "bootstrap_seed": int(bootstrap_seed),
        "replicates": int(replicates),
        "grid": grid.to_dict(),
        "temperature_C_segments": point["temperature_C"],
        "covered": covered,
        "strip_values": strip_values,
        "point_error": {
            key: (np.asarray(point[key], dtype=float) - np.asarray(value)).tolist()
            for key, value in truth.items()
        },
        "band_halfwidth_90": {
            key: ((np.asarray(band[key]["hi_90"]) - np.asarray(band[key]["lo_90"])) / 2).tolist()
            for key in truth
        },
    }


def strip_coverage(spec, base, cards: dict, draws, strips: dict) -> dict:
    """T at the activation level of the temperature-memory cases: bands against the truth.

    ``cards``: the ``refined`` and the ``least_squares`` card of the realisation's master
    curve. ``strips``: ``protocols`` (case -> Protocol), ``settings`` (as for
    :func:`smpvisco.analysis.strip_bands.strip_predictions`), ``replicates`` (how many of
    ``draws`` to run), ``n_branches`` (the dense truth card), ``key``, ``levels``. The noise
    band is the replicates' percentile band; the total band widens it by the larger of
    |T(card) - T(refined card)| (discretisation) and |T(card) - T(least-squares card)|
    (model form), as the identification bands are widened.

    Returns
    -------
    dict
        ``covered`` (as :func:`judge`, one point per case) and ``values`` (per case the
        truth's, the card's, the other cards' and the replicates' temperatures).
    """
    from smpvisco.analysis.strip_bands import strip_predictions

    def temperatures(card: dict) -> dict:
        cases = strip_predictions(card, strips["protocols"], strips["settings"])["cases"]
        return {case: cases[case][strips["key"]] for case in strips["protocols"]}

    point = temperatures(base.series.to_dict())
    other = {name: temperatures(card.to_dict()) for name, card in cards.items()}
    truth = temperatures(virtual.dense_prony(spec, strips["n_branches"]))
    runs = [temperatures(d["card"]) for d in draws[: strips["replicates"]]]
    covered, recorded = {}, {}
    for case in strips["protocols"]:
        values = np.array([r[case] for r in runs], dtype=float)
        entry = {}
        widen = max(abs(point[case] - t[case]) for t in other.values())
        for level in strips["levels"]:
            pct = int(round(100 * level))
            lo, hi = np.quantile(
                values, [0.5 - level / 2, 0.5 + level / 2], method=bs.QUANTILE_METHOD
            )
            entry[f"noise_{pct}"] = [bool(lo <= truth[case] <= hi)]
            entry[f"total_{pct}"] = [bool(lo - widen <= truth[case] <= hi + widen)]
        covered[f"{strips['key']}:{case}"] = entry
        recorded[case] = {
            "truth": truth[case],
            "card": point[case],
            **{name: t[case] for name, t in other.items()},
            "replicates": values.tolist(),
        }
    return {"covered": covered, "values": recorded}


# the acceptance range for a 90 % band; other levels are judged against their
# nominal value only
ACCEPTANCE = {90: (0.80, 0.97)}
CONFIDENCE = 0.95  # of the interval on each coverage
BOOTSTRAP_DRAWS = 10000  # resamples of the realisations (curves' interval)
BOOTSTRAP_SEED = 0


def clopper_pearson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of a binomial proportion, k successes of n.

    Parameters
    ----------
    k, n : int
        Realisations whose band covers the truth; realisations.
    confidence : float
        Two-sided confidence of the interval.

    Returns
    -------
    tuple of float
        Lower and upper limit; 0 and 1 at k = 0 and k = n.
    """
    from scipy.stats import beta

    alpha = 1.0 - confidence
    lo = 0.0 if k == 0 else float(beta.ppf(alpha / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - alpha / 2, k + 1, n - k))
    return lo, hi


def realisation_bootstrap_interval(
    fractions, confidence: float = CONFIDENCE, *, draws: int = BOOTSTRAP_DRAWS
) -> tuple[float, float]:
    """Percentile interval of the mean of per-realisation fractions, resampling realisations.

    The points of one curve are judged on the same realisation and are correlated, so the
    K x points judgements are not binomial; the realisations are independent, so resampling
    them (with a fixed seed) keeps the correlation inside each.

    Parameters
    ----------
    fractions : array_like
        Per realisation, the fraction of the curve's points whose band covers the truth.
    confidence : float
        Two-sided confidence of the interval.
    draws : int
        Bootstrap resamples.

    Returns
    -------
    tuple of float
    """
    fractions = np.asarray(fractions, dtype=float)
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    picks = rng.integers(0, fractions.size, size=(int(draws), fractions.size))
    means = fractions[picks].mean(axis=1)
    alpha = 1.0 - confidence
    lo, hi = np.quantile(means, [alpha / 2, 1 - alpha / 2])
    return float(lo), float(hi)


def verdict(coverage: float, interval: tuple[float, float], pct: int) -> str:
    """The coverage against the nominal level and, for 90 % bands, the 80-97 % range.

    Parameters
    ----------
    coverage : float
        The measured coverage.
    interval : tuple of float
        Its confidence interval.
    pct : int
        The band's nominal level in percent.

    Returns
    -------
    str
        ``inside 80-97 %``; ``consistent with 0.90 (interval contains 0.90) but outside
        80-97 %``; ``inconsistent``. Levels without a range: ``consistent with 0.95
        (interval contains 0.95)`` or ``inconsistent``.
    """
    nominal = pct / 100.0
    consistent = interval[0] <= nominal <= interval[1]
    if pct in ACCEPTANCE:
        lo, hi = ACCEPTANCE[pct]
        if lo <= coverage <= hi:
            return f"inside {round(100 * lo)}-{round(100 * hi)} %"
        if consistent:
            return (
                f"consistent with {nominal:.2f} (interval contains {nominal:.2f}) but outside "
                f"{round(100 * lo)}-{round(100 * hi)} %"
            )
        return "inconsistent"
    return (
        f"consistent with {nominal:.2f} (interval contains {nominal:.2f})"
        if consistent
        else ("inconsistent")
    )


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


def calibrated_percentile_coverage(n: int, level: float, *, draws: int = 100_000) -> float:
    """Expected coverage of a central percentile band of ``n`` replicates whose spread is
    exactly the estimate's noise (normal errors, the replicates' quantiles as in
    :func:`smpvisco.analysis.bootstrap.percentile_band`).

    The band contains the truth when the estimate's own error lies between the replicates'
    quantiles: a new draw between the empirical quantiles of ``n``, which with the
    positions p (n + 1) is close to ``level`` (0.91 at n = 30 for 90 %) except where the
    band stops at the extreme replicates (0.82 at n = 10).
    Monte Carlo with a fixed seed; its standard error is about 0.001.

    Parameters
    ----------
    n : int
        Replicates behind the band.
    level : float
        Nominal level of the band.
    draws : int
        Monte Carlo bands.

    Returns
    -------
    float
    """
    rng = np.random.default_rng([BOOTSTRAP_SEED, int(n)])
    replicates = rng.standard_normal((int(draws), int(n)))
    lo, hi = np.quantile(
        replicates, [0.5 - level / 2, 0.5 + level / 2], axis=1, method=bs.QUANTILE_METHOD
    )
    new = rng.standard_normal(int(draws))
    return float(np.mean((lo <= new) & (new <= hi)))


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

    Returns
    -------
    list of dict
        One row per quantity and band (``noise_90``, ``total_90``, ...), with ``K`` and
        ``R``.
    """
    rows = []
    first = realisations[0]["covered"]
    expected = {}
    for key, kinds in first.items():
        n = _band_replicates(realisations[0], key)
        for kind in kinds:
            pct = int(kind.rsplit("_", 1)[1])
            if (n, pct) not in expected:
                expected[n, pct] = calibrated_percentile_coverage(n, pct / 100.0)
            rows.append(
                {
                    "quantity": key,
                    "band": kind,
                    "K": len(realisations),
                    "R": realisations[0]["replicates"],
                    **coverage_row(_hits(realisations, key, kind), pct),
                    "band_replicates": n,
                    "calibrated_noise_coverage": expected[n, pct],
                }
            )
    return rows


def coverage_metrics(rows: list[dict]) -> dict:
    """Flat metrics for the checks and the report: ``<quantity>_<band>_mean`` / ``_min``
    and the interval ``_lo`` / ``_hi`` of each coverage."""
    out = {"K": rows[0]["K"], "R": rows[0]["R"]}
    for row in rows:
        name = f"{row['quantity']}_{row['band']}"
        out[f"{name}_mean"] = row["coverage_mean"]
        out[f"{name}_min"] = row["coverage_min"]
        out[f"{name}_lo"] = row["interval_lo"]
        out[f"{name}_hi"] = row["interval_hi"]
    return out


def rms_spread_of_normal_draws(n: int, statistic: str, *, draws: int = 20_000) -> float:
    """Root mean square, over sets of ``n`` standard normal draws, of their 90 % half-width
    (quantiles as in the bands) or of their standard deviation (``ddof=1``).

    The half-width of 30 draws has an RMS of about 1.5, not 1.645; the SD's is 1 (its
    square is unbiased). Dividing an observed RMS spread by this scale gives an unbiased
    noise variance for normal errors. Monte Carlo with a fixed seed.

    Parameters
    ----------
    n : int
        Draws per set (the replicates behind a band).
    statistic : str
        ``halfwidth_90`` or ``sd``.
    draws : int
        Monte Carlo sets.

    Returns
    -------
    float
    """
    x = np.random.default_rng([BOOTSTRAP_SEED, int(n), 1]).standard_normal((int(draws), int(n)))
    if statistic == "halfwidth_90":
        lo, hi = np.quantile(x, [0.05, 0.95], axis=1, method=bs.QUANTILE_METHOD)
        spread = (hi - lo) / 2
    elif statistic == "sd":
        spread = np.std(x, axis=1, ddof=1)
    else:
        raise ValueError(f"unknown statistic {statistic!r}")
    return float(np.sqrt(np.mean(spread**2)))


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
