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
least-squares card, whichever is larger. A point whose band has zero width by construction is
left out of the coverage (the reference segment's shift factor, when the replicates keep
its temperature: 0 in every replicate; with the read-out redrawn it has a band and is
judged).

What a row measures. With one truth (``uncertainty.coverage.truths: fixed``) the card's
deterministic error is the same in every realisation. Where it is large against the noise
(:data:`BIAS_DOMINATED_SD`), the total band is a deterministic bound on it, and whether
the band contains the truth is decided by whether the bound holds, nearly alike in every
realisation: a coverage of such a row is the fraction of points where the bound happens to
hold, not a frequency. Those rows report the bound instead (:func:`bound_columns`: in how
many realisations it holds, how tight it is, its smallest margin). Over an ensemble of
truths (``truths: ensemble``, :func:`realisation_truth`) the card's error and the error
estimate's own error vary from one realisation to the next, and the fraction of
realisations whose band contains the truth is a coverage again.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from smpvisco.analysis import bootstrap as bs
from smpvisco.core.errors import InputError
from smpvisco.identification.chain import identify, least_squares_route, master_curve_arrays
from smpvisco.identification.dataset import load_dataset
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


def realisation_truth(truth_yaml, coverage: dict, k: int) -> virtual.VirtualSpecimen:
    """The truth behind realisation ``k``: the shipped one, or a member of an ensemble.

    ``coverage["truths"]``: ``fixed`` (every realisation the truth of ``truth_yaml``, new
    noise only: the study measures the bands on one material) or ``ensemble`` (realisation
    k's own truth, :func:`smpvisco.synthetic.virtual.perturbed_truth` with
    ``truth_perturbation`` and index k: over materials, the card's deterministic error and
    the error estimate's own error vary, so how often "noise + bound" contains the truth
    is a frequency; docs/uncertainty.md).

    Parameters
    ----------
    truth_yaml : str or Path
        The virtual specimen's truth file.
    coverage : dict
        The ``uncertainty.coverage`` section.
    k : int
        Realisation index.

    Returns
    -------
    VirtualSpecimen
    """
    spec = virtual.load_truth(truth_yaml)
    if coverage.get("truths", "fixed") == "fixed":
        return spec
    return virtual.perturbed_truth(spec, coverage["truth_perturbation"], int(k))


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
    has zero width by construction)? Inside exactly where :func:`band_margins` is >= 0
    (a NaN margin, from a NaN edge or truth, is not inside)."""
    return {
        key: {
            name: [None if m is None else bool(m >= 0) for m in margins]
            for name, margins in entry.items()
        }
        for key, entry in band_margins(band, truth, levels).items()
    }


def band_margins(band: dict, truth: dict, levels) -> dict:
    """Per quantity, band kind and level: how far inside its band the truth lies.

    The signed distance min(truth - lo, hi - truth), in the quantity's units: >= 0 exactly
    where :func:`judge` says covered, negative by how much the band misses; None where the
    band has zero width by construction. For a total band centred on the card it is
    total_error + noise half-width - |card - truth|: the margin by which the bound holds.

    Parameters
    ----------
    band : dict
        Per quantity ``lo_<pct>``, ``hi_<pct>``, ``total_lo_<pct>``, ``total_hi_<pct>``
        (``bootstrap.with_total_bands``).
    truth : dict
        Per quantity, the truth on the same points (:func:`truth_values`).
    levels : sequence of float
        Band levels.

    Returns
    -------
    dict
        As :func:`judge`, with the margins (float or None) instead of booleans.
    """
    out = {}
    for key, values in truth.items():
        values = np.asarray(values, dtype=float)
        entry = {}
        for level in levels:
            pct = int(round(100 * level))
            for kind, prefix in (("noise", ""), ("total", "total_")):
                lo = np.asarray(band[key][f"{prefix}lo_{pct}"], dtype=float)
                hi = np.asarray(band[key][f"{prefix}hi_{pct}"], dtype=float)
                margin = np.minimum(values - lo, hi - values)
                entry[f"{kind}_{pct}"] = [
                    None if width == 0 else float(m)
                    for m, width in zip(margin, hi - lo, strict=True)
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
    truths: str = "fixed",
):
    """One coverage realisation (module docstring); returns a JSON-ready dict.

    Parameters
    ----------
    truth_yaml, config
        The virtual specimen's truth file, or its truth (:func:`realisation_truth`); the
        workflow config (dataset, ingest, mastercurve, spectrum, prony, dma).
    seed, replicates, bootstrap_seed : int
        Noise seed of the realisation's raw data; bootstrap replicates R; their seed (its
        own for each realisation: :func:`realisation_seeds`).
    refined_terms_factor : int
        Terms of the refined card per configured term (discretisation error).
    strips : dict, optional
        When given, also the activation temperatures of the temperature-memory cases
        (:func:`strip_coverage`).
    truths : str
        ``fixed`` or ``ensemble`` (``uncertainty.coverage.truths``): recorded, and for an
        ensemble the drawn truth's parameters with it
        (:func:`smpvisco.synthetic.virtual.truth_parameters`).

    Returns
    -------
    dict
        ``covered`` and ``margin`` (:func:`judge`, :func:`band_margins`: per quantity, band
        kind and level, per point), ``point_error`` (card - truth), ``total_error`` (the
        widening of the total band), the noise band's half-width and the grid. For a drawn
        truth on whose data the chain stops with an ``InputError``: the seeds, the truth
        and ``failed`` (the message) only.
    """
    spec = truth_yaml
    if not isinstance(spec, virtual.VirtualSpecimen):
        spec = virtual.load_truth(truth_yaml)
    head = {
        "truths": truths,
        **({"truth": virtual.truth_parameters(spec)} if truths == "ensemble" else {}),
        "seed": int(seed),
        "bootstrap_seed": int(bootstrap_seed),
        "replicates": int(replicates),
    }
    try:
        judged = _judged(
            spec,
            config,
            seed,
            replicates=replicates,
            bootstrap_seed=bootstrap_seed,
            refined_terms_factor=refined_terms_factor,
            strips=strips,
        )
    except InputError as exc:
        # a drawn truth whose data the identification stops on (the chain's own checks,
        # e.g. negative Prony moduli): an outcome of the ensemble, counted in the table;
        # the shipped truth must identify, so there it stops the study as before
        if truths != "ensemble":
            raise
        return {**head, "failed": str(exc)}
    return {**head, **judged}


def _judged(spec, config: dict, seed: int, **options) -> dict:
    """The body of :func:`realisation`: data, identification, bands, judgements."""
    replicates, bootstrap_seed = options["replicates"], options["bootstrap_seed"]
    segments, report = _raw_data(spec, config, seed)
    base = identify(segments, config, source=f"realisation {seed}")
    grid = _grid(spec, base, config)
    point = bs.predictions(base, grid)
    draws = bs.run_replicates(
        segments, report, config, grid.log10_t, range(replicates), seed=bootstrap_seed
    )
    draws = [bs.with_sweep(d, grid) for d in draws]
    levels = (0.9, 0.95)
    references = _references(base, config, options["refined_terms_factor"])
    errors = references.errors(base.series, grid)
    band = bs.with_total_bands(
        bs.bands(draws, levels), errors["discretisation"], errors.get("model_form")
    )
    truth = truth_values(spec, grid, point["temperature_C"], config["mastercurve"]["T_ref"])
    covered = judge(band, truth, levels)
    margin = band_margins(band, truth, levels)
    strip_values = {}
    if options["strips"]:
        cards = _strip_reference_cards(references)
        judged = strip_coverage(spec, base, cards, draws, {**options["strips"], "levels": levels})
        covered.update(judged["covered"])
        margin.update(judged["margin"])
        strip_values = judged["values"]
    return {
        "grid": grid.to_dict(),
        "temperature_C_segments": point["temperature_C"],
        "covered": covered,
        "strip_values": strip_values,
        **_errors_and_widths(point, band, truth),
        "margin": margin,
    }


def _raw_data(spec, config: dict, seed: int):
    """New raw data of ``spec`` with noise seed ``seed``, ingested as the workflow does."""
    with tempfile.TemporaryDirectory(prefix="smpvisco-coverage-") as tmp:
        virtual.generate(spec, tmp, seed=seed)
        options = {**config["dataset"], **config["ingest"]}
        return load_dataset(Path(tmp) / "relaxation", "segments", options)


def _errors_and_widths(point: dict, band: dict, truth: dict) -> dict:
    """Per quantity: card - truth, the noise band's 90 % half-width, the total widening."""
    return {
        "point_error": {
            key: (np.asarray(point[key], dtype=float) - np.asarray(value)).tolist()
            for key, value in truth.items()
        },
        "band_halfwidth_90": {
            key: ((np.asarray(band[key]["hi_90"]) - np.asarray(band[key]["lo_90"])) / 2).tolist()
            for key in truth
        },
        "total_error": {key: band[key]["total_error"] for key in truth},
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
        ``covered`` and ``margin`` (as :func:`judge` and :func:`band_margins`, one point
        per case) and ``values`` (per case the truth's, the card's, the other cards' and
        the replicates' temperatures, and the total band's widening ``total_error``).
    """
    from smpvisco.analysis.strip_bands import strip_predictions

    def temperatures(card: dict) -> dict:
        cases = strip_predictions(card, strips["protocols"], strips["settings"])["cases"]
        return {case: cases[case][strips["key"]] for case in strips["protocols"]}

    point = temperatures(base.series.to_dict())
    other = {name: temperatures(card.to_dict()) for name, card in cards.items()}
    truth = temperatures(virtual.dense_prony(spec, strips["n_branches"]))
    runs = [temperatures(d["card"]) for d in draws[: strips["replicates"]]]
    covered, margins, recorded = {}, {}, {}
    for case in strips["protocols"]:
        values = np.array([r[case] for r in runs], dtype=float)
        entry, margin = {}, {}
        widen = max(abs(point[case] - t[case]) for t in other.values())
        for level in strips["levels"]:
            pct = int(round(100 * level))
            lo, hi = np.quantile(
                values, [0.5 - level / 2, 0.5 + level / 2], method=bs.QUANTILE_METHOD
            )
            entry[f"noise_{pct}"] = [bool(lo <= truth[case] <= hi)]
            entry[f"total_{pct}"] = [bool(lo - widen <= truth[case] <= hi + widen)]
            margin[f"noise_{pct}"] = [float(min(truth[case] - lo, hi - truth[case]))]
            margin[f"total_{pct}"] = [float(min(truth[case] - lo, hi - truth[case]) + widen)]
        covered[f"{strips['key']}:{case}"] = entry
        margins[f"{strips['key']}:{case}"] = margin
        recorded[case] = {
            "truth": truth[case],
            "card": point[case],
            **{name: t[case] for name, t in other.items()},
            "replicates": values.tolist(),
            "total_error": float(widen),
        }
    return {"covered": covered, "margin": margins, "values": recorded}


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


# A point is bias-dominated when |median over realisations of (estimate - truth)| exceeds
# BIAS_DOMINATED_SD standard deviations of the estimate over realisations. Why 2: a
# calibrated 90 % noise band is the estimate +- 1.645 SD, and with a bias of b SD it
# contains the truth with probability Phi(1.645 - b) - Phi(-1.645 - b): 0.90 at b = 0,
# 0.50 at b = 1.645, 0.36 at b = 2, 0.13 at b = 2.5. Beyond 2 SD a noise band's coverage
# has collapsed below one half, and the error has the bias's sign in Phi(2) = 97.7 % of
# realisations, so whether the total band contains the truth is decided by whether its
# deterministic widening bounds the bias, the same way in nearly every realisation of one
# truth: a bound that holds or fails, not a coverage frequency.
BIAS_DOMINATED_SD = 2.0


def bias_in_noise_sds(errors) -> np.ndarray:
    """Per point, the estimate's bias in units of its noise.

    Parameters
    ----------
    errors : array_like
        Realisations x points: estimate - truth.

    Returns
    -------
    ndarray
        |median over realisations| / SD over realisations (``ddof=1``); NaN where both
        are 0 (a point fixed by construction) or there is one realisation.
    """
    errors = np.asarray(errors, dtype=float)
    if errors.shape[0] < 2:
        return np.full(errors.shape[1], np.nan)
    sd = np.std(errors, axis=0, ddof=1)
    median = np.abs(np.median(errors, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where((sd == 0) & (median == 0), np.nan, median / sd)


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
        Judged :func:`realisation` results.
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
