"""Bands on the membrane's claim-8 temperatures (smpvisco.analysis.uncertainty.membrane_bands): the
band assembly on hand-made numbers, the sub-increment extremum, the claim-8 band verdicts,
and the opt-in target end to end on the CI mesh."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from helpers.workflow import CI_CONFIG, dry_run_jobs, make_workdir, snakemake

from smpvisco.analysis.claims import band_verdicts as bv
from smpvisco.analysis.uncertainty import membrane_bands as mb
from smpvisco.fe.holes import recovery_sequence
from smpvisco.reporting import uncertainty_section as us

KEYS = ("onset_C", "most_open_vertex_C", "aspect_open")


def test_vertex_of_a_parabola_on_unequal_steps_is_exact():
    # y = 2 (T - 83.3)^2 + 1.7 sampled at unequal steps: a parabola through three of its own
    # points is itself, so the vertex is exact to round-off
    T = np.array([78.0, 80.0, 82.0, 83.5, 85.5, 87.5])
    y = 2.0 * (T - 83.3) ** 2 + 1.7
    i = int(np.argmin(y))
    assert T[i] == 83.5
    assert mb.extremum_vertex(T, y, i) == pytest.approx(83.3, abs=1e-9)
    # a maximum too, and an extreme point at an end of the curve stays where it is
    assert mb.extremum_vertex(T, -y, i) == pytest.approx(83.3, abs=1e-9)
    assert mb.extremum_vertex(T, T, 0) == 78.0 and mb.extremum_vertex(T, T, 5) == 87.5


def _replicate(k: int) -> dict:
    return {"onset_C": 40.0 + k, "most_open_vertex_C": 80.0 + 0.1 * k, "aspect_open": 1.7}


def test_bands_without_a_model_form_reference_widen_by_the_discretisation_alone():
    """A least-squares card has no model-form reference (bootstrap.reference_cards): no
    least-squares run, the total band widened by |card - refined| and the error absent."""
    replicates = [_replicate(k) for k in range(21)]
    point = {"onset_C": 50.0, "most_open_vertex_C": 81.0, "aspect_open": 1.75}
    refined = {"onset_C": 50.5, "most_open_vertex_C": 81.2, "aspect_open": 1.70}
    bands = mb.membrane_bands(replicates, point, refined=refined, least_squares=None, levels=[0.9])
    onset = bands["quantities"]["onset_C"]
    assert onset["model_form_error"] is None
    assert onset["total_error"] == onset["discretisation_error"] == pytest.approx(0.5)
    assert onset["total_lo_90"] == pytest.approx(onset["lo_90"] - 0.5)
    assert onset["total_hi_90"] == pytest.approx(onset["hi_90"] + 0.5)


def test_band_assembly_on_known_numbers():
    # 21 replicates 0..20 above a base: quantile p at the position p (21 + 1) of the sorted
    # values (1-based), 1.1 and 20.9 for the 90 % band, 5.5 and 16.5 for the 50 % band
    replicates = [_replicate(k) for k in range(21)]
    point = {"onset_C": 50.0, "most_open_vertex_C": 81.0, "aspect_open": 1.75}
    refined = {"onset_C": 50.5, "most_open_vertex_C": 81.2, "aspect_open": 1.70}
    least_squares = {"onset_C": 48.0, "most_open_vertex_C": 81.1, "aspect_open": 1.75}
    bands = mb.membrane_bands(
        replicates, point, refined=refined, least_squares=least_squares, levels=[0.9, 0.5]
    )
    assert bands["n_replicates"] == 21 and bands["levels"] == [0.9, 0.5]
    onset = bands["quantities"]["onset_C"]
    assert onset["median"] == 50.0
    assert (onset["lo_90"], onset["hi_90"]) == pytest.approx((40.1, 59.9))
    assert (onset["lo_50"], onset["hi_50"]) == pytest.approx((44.5, 55.5))
    assert onset["card"] == 50.0
    assert onset["discretisation_error"] == pytest.approx(0.5)
    assert onset["model_form_error"] == pytest.approx(2.0)
    # widened by the larger error on each side
    assert onset["total_error"] == pytest.approx(2.0)
    assert (onset["total_lo_90"], onset["total_hi_90"]) == pytest.approx((38.1, 61.9))
    vertex = bands["quantities"]["most_open_vertex_C"]
    assert (vertex["lo_90"], vertex["hi_90"]) == pytest.approx((80.01, 81.99))
    assert vertex["total_error"] == pytest.approx(0.2)  # discretisation the larger here
    assert vertex["total_hi_90"] == pytest.approx(82.19)
    aspect = bands["quantities"]["aspect_open"]
    assert aspect["lo_90"] == aspect["hi_90"] == pytest.approx(1.7)
    assert (aspect["total_lo_90"], aspect["total_hi_90"]) == pytest.approx((1.65, 1.75))


def test_a_feature_most_replicates_lack_has_no_band():
    replicates = [_replicate(k) for k in range(4)]
    for r in replicates[:3]:
        r["onset_C"] = math.nan
    point = _replicate(0)
    bands = mb.membrane_bands(replicates, point, refined=point, least_squares=point, levels=[0.9])
    assert math.isnan(bands["quantities"]["onset_C"]["lo_90"])
    with pytest.raises(ValueError, match="two replicate runs"):
        mb.membrane_bands(replicates[:1], point, refined=point, least_squares=point, levels=[0.9])


def _run(curve_T, curve_ar):
    """metrics.json and holes.csv of a run whose heating follows (curve_T, curve_ar)."""
    rows = []
    for step, segment, T, ar in ((0, "start", 160.0, 1.0), (1, "release", 40.0, 3.0)):
        rows += [
            {"step": step, "segment": segment, "temperature_C": T, "hole": h, "aspect_ratio": ar}
            for h in range(4)
        ]
    for s, (T, ar) in enumerate(zip(curve_T, curve_ar, strict=True), start=2):
        rows += [
            {"step": s, "segment": "heat", "temperature_C": T, "hole": h, "aspect_ratio": ar}
            for h in range(4)
        ]
    holes = pd.DataFrame(rows)
    T = np.concatenate([[40.0], curve_T])
    ar = np.concatenate([[3.0], curve_ar])
    metrics = {
        "recovery": recovery_sequence(T, ar, aspect_reference=1.0),
        "pattern": {"release": {"aspect_ratio_mean": 3.0}, "heat": {"aspect_ratio_mean": 1.0}},
    }
    return metrics, holes


def test_predictions_read_the_vertex_between_increments():
    # heating from 40 degC on a 2 degC grid: AR falls to a parabolic minimum at 81.3 degC,
    # rises to a maximum at 126.8 degC and falls back to 1 at 170 degC
    T = np.arange(42.0, 170.1, 2.0)
    ar = np.where(
        T < 104.0,
        1.6 + 1.4 * ((T - 81.3) / 41.3) ** 2,
        np.where(T < 150.0, 3.6 - 0.001 * (T - 126.8) ** 2, 1.0 + (170.0 - T) * 0.1),
    )
    metrics, holes = _run(T, ar)
    p = mb.membrane_predictions(metrics, holes, "heat")
    # the readings at an increment are quantised to the 2 degC grid ...
    assert p["most_open_C"] == 82.0 and p["most_closed_C"] == 126.0
    # ... the vertex recovers the parabolas' extremes, which the grid does not contain
    assert p["most_open_vertex_C"] == pytest.approx(81.3, abs=1e-6)
    assert p["most_closed_vertex_C"] == pytest.approx(126.8, abs=1e-6)
    assert p["aspect_start"] == 3.0 and p["pattern_release_aspect_ratio"] == 3.0
    assert "pattern_heat_aspect_ratio" not in p  # the heating itself is no programmed state
    # a run without the feature gives NaN, not a number
    flat = mb.membrane_predictions(*_run(T, np.full_like(T, 3.0)), "heat")
    assert math.isnan(flat["most_open_C"]) and math.isnan(flat["most_open_vertex_C"])


def test_resolution_names_the_increment_and_the_mesh_bound():
    steps = pd.DataFrame(
        {
            "temperature_C": [160.0, 40.0, 40.0, 41.0, 43.0, 45.0, 46.5],
            "segment": ["start", "cool", "release", "heat", "heat", "heat", "heat"],
        }
    )
    r = mb.resolution(steps, "heat", "mesh")
    assert r["heating_increment_C"] == 2.0
    assert r["quantised_to_increment"] == ["most_closed_C", "most_open_C"]
    assert r["mesh_bound_C"] == 0.35
    assert mb.resolution(steps, "heat", "other")["mesh_bound_C"] is None


def _entry(lo: float, hi: float) -> dict:
    return {"median": 0.5 * (lo + hi), "lo_95": lo, "hi_95": hi, "total_lo_95": lo - 1.0,
            "total_hi_95": hi + 1.0}  # fmt: skip


def test_claim_8_is_judged_only_with_membrane_bands():
    paper = {"membrane_sequence_C": [70.0, 85.0, 125.0, 170.0]}
    without = [c for c in bv.claim_band_checks({}, {}, {}, paper) if c.claim == 8]
    assert len(without) == 1 and without[0].inside is None and not without[0].intervals
    membrane = {
        "onset_C": _entry(48.0, 49.0),
        "most_open_vertex_C": _entry(81.0, 82.0),
        "most_closed_vertex_C": _entry(125.5, 126.5),
        "complete_C": _entry(167.5, 168.5),
    }
    checks = [c for c in bv.claim_band_checks({}, {}, {}, paper, membrane=membrane) if c.claim == 8]
    assert [c.paper for c in checks] == [70.0, 85.0, 125.0, 170.0]
    # total bands 47-50, 80-83, 124.5-127.5, 166.5-169.5
    assert [c.inside for c in checks] == [False, False, True, False]
    assert checks[0].distance == pytest.approx(20.0) and checks[0].direction == "above"
    assert checks[1].distance == pytest.approx(2.0) and checks[3].distance == pytest.approx(0.5)
    assert all(c.band == "total" for c in checks) and bv.claim_verdict(checks) is False


def test_the_claim_bands_artifact_judges_claim_8_when_the_membrane_bands_exist():
    config = {"paper": {"membrane_sequence_C": [70.0, 85.0, 125.0, 170.0]}}
    bands = {"quantities": {"onset_C": _entry(48.0, 49.0)}}
    out = us.claim_band_metrics(
        {"uncertainty": {"n_replicates": 8}, "membrane_bands": bands}, config
    )
    onset = out["claim_8_1"]
    assert onset["quantity"] == "membrane onset [degC]" and onset["band"] == "total"
    assert (onset["lo_95"], onset["hi_95"], onset["inside"]) == (47.0, 50.0, False)
    # the other three have no band in this file: shown, not judged
    assert out["claim_8_2"]["inside"] is None and "lo_95" not in out["claim_8_2"]
    alone = us.claim_band_metrics({"uncertainty": {"n_replicates": 8}}, config)
    assert alone["claim_8_1"]["quantity"] == "membrane recovery temperatures [degC]"
    assert "claim_8_2" not in alone


# --- the opt-in target on the CI mesh ---------------------------------------------------------


@pytest.mark.slow
@pytest.mark.workflow  # starts Snakemake
def test_default_run_leaves_the_membrane_bands_out(tmp_path):
    workdir = make_workdir(tmp_path / "run")
    jobs = dry_run_jobs(workdir, "--configfile", CI_CONFIG)
    assert "simulate_membrane" in jobs and "bootstrap_identification" in jobs
    opt_in = {"membrane_replicate_card", "membrane_reference_cards", "simulate_membrane_card"}
    assert not opt_in & set(jobs) and "collect_membrane_bands" not in jobs
    # the target pulls one FE job per replicate card and one per reference card
    jobs = dry_run_jobs(workdir, "membrane_bands", "--configfile", CI_CONFIG)
    assert jobs["simulate_membrane_card"] == 8 + 2 and jobs["membrane_replicate_card"] == 8
    # a least-squares card: one reference card (discretisation), no model-form run
    ls_card = tmp_path / "ls_card.yaml"
    ls_card.write_text("prony_least_squares: {card: true}\n")
    jobs = dry_run_jobs(workdir, "membrane_bands", "--configfile", CI_CONFIG, str(ls_card))
    assert jobs["simulate_membrane_card"] == 8 + 1 and jobs["membrane_reference_cards"] == 1
    # more membrane replicates than the bootstrap draws: all the draws, as the strip bands
    override = tmp_path / "few_draws.yaml"
    override.write_text("uncertainty:\n  replicates: 4\n")
    jobs = dry_run_jobs(workdir, "membrane_bands", "--configfile", CI_CONFIG, str(override))
    assert jobs["membrane_replicate_card"] == 4


@pytest.mark.slow
@pytest.mark.workflow  # starts Snakemake
def test_membrane_bands_on_the_ci_mesh(ci_run_copy, tmp_path):
    """The opt-in target in a copy of the shared CI run (tests/conftest.py): the card, its
    bootstrap and its own membrane run are the CI run's (the same configuration, so the same
    jobs a fresh workdir would run first); the target adds the replicate and reference cards
    and their FE runs. Two membrane replicates, the schema's minimum: every assertion here is
    structural (counts, the card's own reading, bands that enclose their median, the widening
    by the larger error, distinct replicates), none a tolerance that needs more draws, and
    each FE run on the CI mesh is about a minute of CPU."""
    workdir = ci_run_copy
    override = tmp_path / "membrane_bands.yaml"
    override.write_text("uncertainty:\n  membrane:\n    replicates: 2\n")
    snakemake(workdir, "membrane_bands", "--configfile", CI_CONFIG, str(override))
    bands = json.loads((workdir / "results/uncertainty/membrane_bands.json").read_text())
    assert bands["n_replicates"] == 2 and sorted(bands["replicates"]) == ["0", "1"]
    assert bands["resolution"]["mesh_key"] == "mesh_ci"
    assert 0.0 < bands["resolution"]["heating_increment_C"] <= 2.0 + 1e-9
    card = json.loads((workdir / "results/membrane/metrics.json").read_text())["recovery"]
    for key in ("onset_C", "most_open_C", "most_closed_C", "complete_C", "aspect_open"):
        entry = bands["quantities"][key]
        # the card's value is the workflow's own claim-8 reading, and the bands enclose
        assert entry["card"] == card[key]
        for pct in (90, 95):
            assert entry["lo_" + str(pct)] <= entry["median"] <= entry["hi_" + str(pct)]
            assert entry[f"total_lo_{pct}"] <= entry[f"lo_{pct}"]
            assert entry[f"total_hi_{pct}"] >= entry[f"hi_{pct}"]
        assert entry["total_error"] == max(entry["discretisation_error"], entry["model_form_error"])
    # the vertex lies within one increment of the reading it refines
    step = bands["resolution"]["heating_increment_C"]
    for key, vertex in mb.VERTEX.items():
        assert abs(bands["quantities"][vertex]["card"] - card[key]) <= step
    # the replicate cards differ from each other
    onsets = [r["onset_C"] for r in bands["replicates"].values()]
    assert len(set(onsets)) == 2
