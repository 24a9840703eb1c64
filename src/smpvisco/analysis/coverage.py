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
from smpvisco.identification.chain import identify, master_curve_arrays
from smpvisco.identification.ingest import load_dataset
from smpvisco.synthetic import virtual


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
        Noise seed of the realisation's raw data; bootstrap replicates R; their seed.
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
    log10_t_master, _ = master_curve_arrays(base)
    grid = bs.PredictionGrid.from_config(
        config, (log10_t_master.min(), log10_t_master.max()), points=21
    )
    point = bs.predictions(base, grid)
    draws = bs.run_replicates(
        segments, report, config, grid.log10_t, range(replicates), seed=bootstrap_seed
    )
    draws = [bs.with_sweep(d, grid) for d in draws]
    levels = (0.9, 0.95)
    master = (*master_curve_arrays(base), base.shift.shift_function, base.poly)
    refined = bs.refined_card(*master, config, refined_terms_factor)
    least_squares = bs.least_squares_card(*master, config)
    errors = bs.card_errors(base.series, refined=refined, least_squares=least_squares, grid=grid)
    band = bs.with_total_bands(
        bs.bands(draws, levels), errors["discretisation"], errors["model_form"]
    )
    truth = truth_values(spec, grid, point["temperature_C"], config["mastercurve"]["T_ref"])
    covered = judge(band, truth, levels)
    strip_values = {}
    if strips:
        cards = {"refined": refined, "least_squares": least_squares}
        judged = strip_coverage(spec, base, cards, draws, {**strips, "levels": levels})
        covered.update(judged["covered"])
        strip_values = judged["values"]
    return {
        "seed": int(seed),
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
            lo, hi = np.quantile(values, [0.5 - level / 2, 0.5 + level / 2])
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


def coverage_table(realisations: list[dict]) -> list[dict]:
    """Coverage per quantity, band kind and level: mean, min and max over the grid points
    (points left out by :func:`judge` do not count)."""
    rows = []
    first = realisations[0]["covered"]
    for key, kinds in first.items():
        for kind in kinds:
            hits = np.array(
                [
                    [np.nan if h is None else float(h) for h in r["covered"][key][kind]]
                    for r in realisations
                ]
            )
            judged = ~np.all(np.isnan(hits), axis=0)
            per_point = np.nanmean(hits[:, judged], axis=0)
            rows.append(
                {
                    "quantity": key,
                    "band": kind,
                    "K": len(realisations),
                    "R": realisations[0]["replicates"],
                    "coverage_mean": float(per_point.mean()),
                    "coverage_min": float(per_point.min()),
                    "coverage_max": float(per_point.max()),
                    "points": int(per_point.size),
                }
            )
    return rows


def coverage_metrics(rows: list[dict]) -> dict:
    """Flat metrics for the checks and the report: ``<quantity>_<band>`` -> mean coverage."""
    out = {"K": rows[0]["K"], "R": rows[0]["R"]}
    for row in rows:
        out[f"{row['quantity']}_{row['band']}_mean"] = row["coverage_mean"]
        out[f"{row['quantity']}_{row['band']}_min"] = row["coverage_min"]
    return out
