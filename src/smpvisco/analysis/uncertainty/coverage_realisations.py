"""Coverage realisations: new raw data of a known truth, identified, bootstrapped and judged.

One realisation is new raw data of a virtual specimen with another noise seed, the
identification chain on them, R bootstrap replicates, the bands, and for each predicted
quantity whether the band contains the truth (:mod:`smpvisco.analysis.uncertainty.
coverage_judging`). Over K realisations the fraction whose band contains the truth is the
coverage (:mod:`smpvisco.analysis.uncertainty.coverage_tables`); a 90 % band should cover
about 90 % of the time.

Notes
-----
Truth conventions as in :mod:`smpvisco.analysis.checks.evaluation`: the recovered
log10 a(T) estimates log10 a_truth(T) - log10 a_truth(T_ref); E(t) and E' are the truth at
T_ref and at T.

Two bands are judged: ``noise``, the percentile band of the replicates, and ``total``, the
noise band widened by the card's discretisation or model-form error, whichever is larger
(:mod:`smpvisco.analysis.uncertainty.total_bands`), and for E' and tan d in quadrature by
the shift law's model-form error: the workflow's own bands
(:mod:`smpvisco.analysis.uncertainty.combined_bands`). A point whose band has zero width by
construction is left out (the reference segment's shift factor when the replicates keep
its temperature).

With one truth (``uncertainty.coverage.truths: fixed``) the card's deterministic error is
the same in every realisation; over an ensemble of truths (``truths: ensemble``,
:func:`realisation_truth`) it varies from one realisation to the next.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from smpvisco.analysis.uncertainty import (
    card_references,
    percentile_bands,
    replicate_predictions,
    replicate_runs,
)
from smpvisco.analysis.uncertainty.combined_bands import combined_bands
from smpvisco.analysis.uncertainty.coverage_judging import band_margins, judge
from smpvisco.analysis.uncertainty.strip_bands import strip_predictions
from smpvisco.core.errors import InputError
from smpvisco.identification.chain import identify, least_squares_route, master_curve_arrays
from smpvisco.identification.dataset import load_dataset
from smpvisco.synthetic import truth_ensemble, truth_file, truth_response, virtual


def realisation_seeds(coverage: dict, k: int) -> tuple[int, int]:
    """Noise seed of realisation ``k``'s raw data and seed of its bootstrap replicates.

    Both change with k. A bootstrap seed shared by all realisations would give every
    realisation the same R standard normal draws (only scaled by its own noise): the
    realisations' bands would share one sampling error of R draws, their judgements would
    not be independent, and the study would measure those particular draws
    (docs/uncertainty.md shows the correlation a shared seed gives).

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


def realisation_truth(truth_yaml, coverage: dict, k: int) -> truth_file.VirtualSpecimen:
    """The truth behind realisation ``k``: the shipped one, or a member of an ensemble.

    ``coverage["truths"]``: ``fixed`` (every realisation the truth of ``truth_yaml``, new
    noise only: the study measures the bands on one material) or ``ensemble`` (realisation
    k's own truth, :func:`smpvisco.synthetic.truth_ensemble.perturbed_truth` with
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
    spec = truth_file.load_truth(truth_yaml)
    if coverage.get("truths", "fixed") == "fixed":
        return spec
    return truth_ensemble.perturbed_truth(spec, coverage["truth_perturbation"], int(k))


def truth_values(
    spec, grid: replicate_predictions.PredictionGrid, temperatures_segments, T_ref
) -> dict:
    """The truth of each banded quantity on the prediction grid.

    A thermorheologically complex truth (a shift law per process) has no log10 a(T): only
    E(t) at T_ref, E' and tan d of the sweep are judged, and ``log10_aT`` is left out (a
    quantity without a truth has nothing to cover).
    """
    omega = 2.0 * np.pi * grid.frequency_hz
    storage, loss = truth_response.dynamic_moduli(spec, omega, grid.temperatures_C)
    t = 10.0**grid.log10_t
    shift = {}
    if spec.thermorheologically_simple:
        offset = float(spec.shift.log10a(T_ref))
        T = np.asarray(temperatures_segments)
        shift = {"log10_aT": np.asarray(spec.shift.log10a(T)) - offset}
    return {
        **shift,
        "log10_E": np.log10(truth_response.relaxation_modulus(spec, t, T=T_ref)),
        "storage_MPa": np.asarray(storage),
        "tan_delta": np.asarray(loss) / np.asarray(storage),
    }


def _grid(spec, base, config: dict) -> replicate_predictions.PredictionGrid:
    """E(t) on 21 times over the realisation's master curve; the DMA section's sweep."""
    log10_t_master, _ = master_curve_arrays(base)
    # a null dma range takes the data's span, here the set points: the measured segment
    # temperatures scatter by mK about them and would move the span's rounding by one dT
    # cell from one realisation to the next, and coverage needs the same grid in each
    return replicate_predictions.PredictionGrid.on_times(
        config,
        replicate_predictions.reduced_times(
            (log10_t_master.min(), log10_t_master.max()), points=21
        ),
        data_temperatures_C=np.asarray(spec.protocol.temperatures, dtype=float),
    )


def _references(base, config: dict, refined_terms_factor: int) -> card_references.ReferenceCards:
    """The reference cards of the configured route on the realisation's master curve."""
    master = (*master_curve_arrays(base), base.shift.shift_function, base.poly)
    return card_references.reference_cards(
        master,
        config,
        refined_terms_factor,
        least_squares=least_squares_route(config),
        n_terms_grid=base.n_terms_grid,
    )


def _strip_reference_cards(references: card_references.ReferenceCards) -> dict:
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
        (:func:`smpvisco.synthetic.truth_ensemble.truth_parameters`).

    Returns
    -------
    dict
        ``covered`` and ``margin`` (:func:`judge`, :func:`band_margins`: per quantity, band
        kind and level, per point), ``point_error`` (card - truth), ``total_error`` (the
        card's widening of the total band), ``shift_law_error`` (the law's sigma added in
        quadrature, per quantity it widens) with ``shift_law`` (the law's record in brief,
        :func:`~smpvisco.analysis.uncertainty.shift_law_bands.with_shift_law_bands`),
        ``superposition_error`` (the two-process widening) with ``superposition``
        (:func:`~smpvisco.analysis.uncertainty.superposition_bands.
        with_superposition_bands`), the noise band's half-width and the grid. For a drawn
        truth on whose data the chain stops with an ``InputError``: the seeds, the truth
        and ``failed`` (the message) only.
    """
    spec = truth_yaml
    if not isinstance(spec, truth_file.VirtualSpecimen):
        spec = truth_file.load_truth(truth_yaml)
    head = {
        "truths": truths,
        **({"truth": truth_ensemble.truth_parameters(spec)} if truths == "ensemble" else {}),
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
    point = replicate_predictions.predictions(base, grid)
    draws = replicate_runs.run_replicates(
        segments, report, config, grid.log10_t, range(replicates), seed=bootstrap_seed
    )
    draws = [replicate_predictions.with_sweep(d, grid) for d in draws]
    levels = (0.9, 0.95)
    references = _references(base, config, options["refined_terms_factor"])
    errors = references.errors(base.series, grid)
    band = combined_bands(draws, levels, errors, base.series, base.shift.shift_fit, grid)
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
        "shift_law": band.get("shift_law"),
        "superposition": band.get("superposition"),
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
        "shift_law_error": {
            key: band[key]["shift_law_error"] for key in truth if "shift_law_error" in band[key]
        },
        "superposition_error": {
            key: band[key]["superposition_error"]
            for key in truth
            if "superposition_error" in band[key]
        },
    }


def strip_coverage(spec, base, cards: dict, draws, strips: dict) -> dict:
    """T at the activation level of the temperature-memory cases: bands against the truth.

    ``cards``: the ``refined`` and the ``least_squares`` card of the realisation's master
    curve. ``strips``: ``protocols`` (case -> Protocol), ``settings`` (as for
    :func:`smpvisco.analysis.uncertainty.strip_bands.strip_predictions`), ``replicates``
    (how many of ``draws`` to run), ``n_branches`` (the dense truth card), ``key``,
    ``levels``. The noise band is the replicates' percentile band; the total band widens it
    by the larger of |T(card) - T(refined card)| (discretisation) and |T(card) -
    T(least-squares card)| (model form), as the identification bands are widened.

    Returns
    -------
    dict
        ``covered`` and ``margin`` (as :func:`judge` and :func:`band_margins`, one point
        per case) and ``values`` (per case the truth's, the card's, the other cards' and
        the replicates' temperatures, and the total band's widening ``total_error``).
    """

    def temperatures(card) -> dict:
        cases = strip_predictions(card, strips["protocols"], strips["settings"])["cases"]
        return {case: cases[case][strips["key"]] for case in strips["protocols"]}

    point = temperatures(base.series)
    other = {name: temperatures(card) for name, card in cards.items()}
    truth = temperatures(truth_response.dense_prony(spec, strips["n_branches"]))
    runs = [temperatures(d["card"]) for d in draws[: strips["replicates"]]]
    covered, margins, recorded = {}, {}, {}
    for case in strips["protocols"]:
        values = np.array([r[case] for r in runs], dtype=float)
        entry, margin = {}, {}
        widen = max(abs(point[case] - t[case]) for t in other.values())
        for level in strips["levels"]:
            pct = int(round(100 * level))
            lo, hi = np.quantile(
                values, [0.5 - level / 2, 0.5 + level / 2], method=percentile_bands.QUANTILE_METHOD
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
