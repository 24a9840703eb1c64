"""The bootstrap for every card route and input format (smpvisco.analysis.uncertainty,
smpvisco.identification.chain): noise estimators against known noise, the replicate draws,
the reference cards of a least-squares card, and end to end on the example configs
(the in-memory chain against the workflow's card, bands that contain the card)."""

from __future__ import annotations

import glob
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers.workflow import EXAMPLE_REPLICATES, EXAMPLE_RUNS, make_workdir, snakemake

from smpvisco.analysis.uncertainty import (
    card_references,
    replicate_noise,
    replicate_predictions,
    replicate_runs,
)
from smpvisco.identification.chain import identify
from smpvisco.identification.curve_noise import curve_noise, local_cubic_residuals
from smpvisco.identification.formats.by_format import ingest_by_format
from smpvisco.identification.prony import PronySeries

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = sorted(glob.glob(str(ROOT / "data/raw/virtual_nafion_sweeps/*.csv")))
LN10 = np.log(10.0)


def test_local_cubic_residuals_vanish_on_a_cubic_and_scale_to_the_noise():
    x = np.sort(np.random.default_rng(1).uniform(-3.0, 5.0, 400))
    cubic = 0.3 - 0.2 * x + 0.05 * x**2 - 0.01 * x**3
    # exact for a cubic (round-off only)
    assert np.max(np.abs(local_cubic_residuals(x, cubic))) < 1e-10
    # on a curve with a steep transition plus noise of 0.002: the estimate recovers it
    # (n = 20000: the standard error of sigma is 0.5 % and the stencil overlap doubles it;
    # 5 % is ten of them; the curvature of tanh over four steps of 0.004 is negligible)
    x = np.linspace(-4.0, 4.0, 20000)
    rng = np.random.default_rng(2)
    y = np.tanh(3.0 * x) + 0.002 * rng.standard_normal(x.size)
    e = local_cubic_residuals(x, y)
    assert np.sqrt(np.mean(e**2)) == pytest.approx(0.002, rel=0.05)


def test_master_curve_noise_of_the_shipped_curve_is_its_stress_noise():
    frame, report = ingest_by_format(
        [str(ROOT / "data/raw/virtual_wlf_master/master_curve.csv")],
        {"format": "master_curve"},
        {},
    )
    # generated with multiplicative noise 0.003 (data/reference/virtual_wlf.yaml): 0.003/ln 10
    # in log10 E; 150 points give a standard error of about 8 %, and what curvature is left
    # over four steps of 0.1 decade only adds: within 25 % above, 10 % below
    sigma = report["noise"]["log10_E"]
    assert 0.9 * 0.003 / LN10 < sigma < 1.25 * 0.003 / LN10


def test_frequency_master_curve_noise_has_both_channels_and_their_correlation():
    omega = np.logspace(-3, 3, 600)
    rng = np.random.default_rng(5)
    z = rng.standard_normal((2, omega.size))
    rho = -0.6
    e_loss = rho * z[0] + np.sqrt(1 - rho**2) * z[1]
    x = omega * 10.0
    frame = pd.DataFrame(
        {
            "omega_rad_s": omega,
            "storage_MPa": (1 + 100 * x**2 / (1 + x**2)) * 10 ** (0.003 * z[0]),
            "loss_MPa": (100 * x / (1 + x**2)) * 10 ** (0.002 * e_loss),
        }
    )
    noise = curve_noise(frame)
    # 600 points: standard errors about 4 % (sigma) and 0.05 (rho); tolerances 3 of them
    assert noise["log10_storage"] == pytest.approx(0.003, rel=0.12)
    assert noise["log10_loss"] == pytest.approx(0.002, rel=0.12)
    assert noise["correlation"] == pytest.approx(rho, abs=0.15)


def test_sweep_noise_of_the_shipped_sweeps_is_their_modulus_noise():
    frame, report = ingest_by_format(
        SWEEPS, {"format": "frequency"}, {"temperature_tolerance_C": 1}
    )
    noise = report["noise"]
    storage = np.median([s["noise_log10_storage"] for s in noise["sweeps"]])
    loss = np.median([s["noise_log10_loss"] for s in noise["sweeps"]])
    # generated with 0.005 multiplicative noise on E' and E'' independently: 0.005/ln 10;
    # 26 sweeps of 16 points, 10 residual degrees of freedom each: the median is within
    # 15 %, and the pooled correlation of 416 residual pairs within 0.15 of zero
    assert storage == pytest.approx(0.005 / LN10, rel=0.15)
    assert loss == pytest.approx(0.005 / LN10, rel=0.15)
    assert abs(noise["correlation"]) < 0.15
    assert len(noise["sweeps"]) == frame["segment"].nunique()


def test_correlated_pair_has_the_asked_correlation():
    rng = np.random.default_rng(9)
    a, b = replicate_noise.correlated_pair(rng, 200_000, 0.7)
    # n = 2e5: standard errors 0.002 (std) and 0.001 (correlation)
    assert np.std(a) == pytest.approx(1.0, abs=0.01)
    assert np.std(b) == pytest.approx(1.0, abs=0.01)
    assert np.corrcoef(a, b)[0, 1] == pytest.approx(0.7, abs=0.01)


def test_given_shift_factors_are_drawn_with_their_std_and_held_without():
    factors = pd.DataFrame(
        {
            "segment": ["T1", "T2", "T3"],
            "temperature_C": [80.0, 100.0, 120.0],
            "log10_aT": [2.0, 0.0, -2.0],
            "log10_aT_std": [0.02, np.nan, 0.05],
        }
    )
    rng = np.random.default_rng(4)
    draws = np.array(
        [
            replicate_noise.replicate_factors(factors, rng)["log10_aT"].to_numpy()
            for _ in range(20000)
        ]
    )
    assert np.all(draws[:, 1] == 0.0)  # no std: held fixed
    # 20000 draws: the sample std is within 1.5 % (3 standard errors)
    assert np.std(draws[:, 0]) == pytest.approx(0.02, rel=0.015)
    assert np.std(draws[:, 2]) == pytest.approx(0.05, rel=0.015)
    assert replicate_noise.replicate_factors(None, rng) is None


def test_master_curve_notes_say_whether_the_shift_is_drawn_or_held(tmp_path):
    frame, report = ingest_by_format(
        [str(ROOT / "data/raw/virtual_wlf_master/master_curve.csv")],
        {"format": "master_curve"},
        {},
    )
    given = ROOT / "data/raw/virtual_wlf_master/shift_factors.csv"
    drawn = replicate_noise.ReplicateModel.of(frame, report, "master_curve", given).notes()
    assert "drawn with their log10_aT_std" in drawn["shift"]
    assert (
        "a(T) = 1 held fixed"
        in replicate_noise.ReplicateModel.of(frame, report, "master_curve").notes()["shift"]
    )
    without = tmp_path / "factors.csv"
    without.write_text(
        "".join(
            line.rsplit(",", 1)[0] + "\n"
            for line in given.read_text().splitlines()
            if not line.startswith("#")
        )
    )
    held = replicate_noise.ReplicateModel.of(frame, report, "master_curve", without).notes()
    assert "held fixed" in held["shift"]


def test_missing_sweep_noise_stops_with_a_message():
    frame, report = ingest_by_format(SWEEPS[:3], {"format": "frequency"}, {})
    del report["noise"]
    with pytest.raises(Exception, match="no sweep noise estimate"):
        replicate_noise.ReplicateModel.of(frame, report, "frequency")


@pytest.mark.slow  # the joint shift of 26 sweeps and three cards: about 5 s of CPU
def test_references_of_a_staircase_card_on_sweeps_use_the_joint_least_squares_card():
    """For frequency inputs the model-form reference is the card ``prony_least_squares.card``
    would give (the joint E'/E'' fit), built by the chain's own copy of that choice:
    compared with ``card_choice.card_from_config`` itself."""
    import yaml

    from smpvisco.identification.card_choice import card_from_config
    from smpvisco.identification.chain import shift_data
    from smpvisco.identification.spectrum import fit_log_polynomial

    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["mastercurve"] = {"T_ref": 160.0, "selected_fit": "best"}
    frame, _ = ingest_by_format(SWEEPS, {"format": "frequency"}, {})
    shift = shift_data(frame, config, dataset_format="frequency", source="sweeps")
    log10_t = shift.master_curve["log10_t_reduced"].to_numpy()
    log10_E = shift.master_curve["log10_E"].to_numpy()
    poly = fit_log_polynomial(log10_t, log10_E, config["spectrum"]["polynomial_order"])
    master = (log10_t, log10_E, shift.shift_function, poly)
    refs = card_references.reference_cards(
        master, config, 4, least_squares=False, master_frequency=shift.master_frequency
    )
    as_card = {**config, "prony_least_squares": {**config["prony_least_squares"], "card": True}}
    expected = card_from_config(
        log10_t,
        log10_E,
        shift.shift_function,
        160.0,
        config=as_card,
        poly=poly,
        master_frequency=shift.master_frequency,
    ).series
    assert refs.model_form.to_dict() == expected.to_dict()
    assert len(refs.refined.tau) > len(expected.tau) and refs.notes == {}


# --------------------------------------------------------------------------- end to end

REPLICATES = {"uncertainty": {"replicates": 4, "replicates_per_job": 4}}
# The strips on a least-squares card: the Nafion segments with that card, on the CI step
# size and the small map of the SLURM test (2 strip replicates, 2 x 2 map from 2 replicate
# cards), so that strip_bands and tm_map run with the route's references.
LS_STRIPS = ("tests/config.ci.yaml", "tests/config.slurm.yaml")
LS_CARD = {"prony_least_squares": {"card": True}}
STRIP_TARGETS = ("results/uncertainty/strip_bands.json", "results/uncertainty/tm_map.csv")
EXAMPLES = {
    # name: (configfiles (none: config.yaml alone), dataset.format, card route)
    "staircase_segments": ((), "segments", "staircase"),
    "acrylate": (("tests/config.virtual_acrylate.yaml",), "segments", "least_squares"),
    "nafion_frequency": (
        ("tests/config.virtual_nafion_frequency.yaml",),
        "frequency",
        "least_squares",
    ),
    "wlf_master": (("tests/config.virtual_wlf_master.yaml",), "master_curve", "least_squares"),
    "least_squares_strips": (LS_STRIPS, "segments", "least_squares"),
}


def _params(workdir: Path, rule: str) -> dict:
    return json.loads((workdir / f"results/provenance/{rule}.json").read_text())["params"]


def run_config(workdir: Path) -> dict:
    """The identification config the workflow ran with, from its provenance records."""
    shift, prony = _params(workdir, "shift_mastercurve"), _params(workdir, "discretise_prony")
    return {
        "dataset": _params(workdir, "validate_inputs")["dataset"],
        "mastercurve": shift["mastercurve"],
        "spectrum": prony["spectrum"],
        "prony": prony["prony"],
        "prony_least_squares": prony["least_squares"],
    }


@pytest.fixture(scope="module", params=sorted(EXAMPLES))
def example(request, tmp_path_factory):
    name = request.param
    configfiles, dataset_format, route = EXAMPLES[name]
    if name in EXAMPLE_RUNS:
        # the example's run that tests/test_examples.py runs too (the same configuration:
        # its config file, the bootstrap on REPLICATES): the session's, tests/conftest.py
        assert EXAMPLE_REPLICATES == REPLICATES and configfiles == (EXAMPLE_RUNS[name][0],)
        return name, request.getfixturevalue("example_run")(name), dataset_format, route
    workdir = make_workdir(tmp_path_factory.mktemp(name) / "run")
    override = workdir / "replicates.yaml"
    targets = ["results/uncertainty/bands.json"]
    if configfiles == LS_STRIPS:
        override.write_text(json.dumps(LS_CARD))  # 4 replicates in 2 jobs, as config.slurm
        targets += STRIP_TARGETS
    else:
        override.write_text(json.dumps(REPLICATES))
    snakemake(workdir, *targets, "--configfile", *configfiles, str(override))
    return name, workdir, dataset_format, route


@pytest.mark.slow
@pytest.mark.workflow  # starts Snakemake
def test_in_memory_chain_gives_the_workflow_card(example, monkeypatch):
    name, workdir, dataset_format, route = example
    monkeypatch.chdir(workdir)  # relative data paths of the config, as the workflow reads them
    config = run_config(workdir)
    frame = pd.read_csv(workdir / "results/segments/segments.csv")
    result = identify(
        frame,
        config,
        dataset_format=dataset_format,
        shift_factors=config["dataset"].get("shift_factors"),
    )
    assert result.route == route
    card = json.loads((workdir / "results/prony/prony.json").read_text())
    # the card as printed: the same JSON, digit for digit (with one BLAS thread, as the
    # workflow's jobs have and `make test` sets: more threads change the last bits of the
    # least-squares card on the Nafion segments)
    assert json.loads(json.dumps(result.series.to_dict())) == card, name


@pytest.mark.slow
@pytest.mark.workflow  # starts Snakemake
def test_bands_are_finite_and_contain_the_card(example):
    name, workdir, dataset_format, route = example
    bands = json.loads((workdir / "results/uncertainty/bands.json").read_text())
    assert bands["n_replicates"] == 4
    card = PronySeries.load_json(workdir / "results/prony/prony.json")
    grid = replicate_predictions.PredictionGrid.from_dict(bands["grid"])
    own = {
        "log10_E": np.log10(card.relaxation_modulus(10.0**grid.log10_t)),
        **replicate_predictions.sweep_predictions(card, grid),
    }
    for key in ("log10_E", "storage_MPa", "tan_delta"):
        lo = np.asarray(bands[key]["total_lo_95"], dtype=float)
        hi = np.asarray(bands[key]["total_hi_95"], dtype=float)
        assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo), key
        # the card's own curve lies inside the total band: with R = 4 the noise band is
        # about the replicates' range, and the card's discretisation error widens it; a
        # replicate identified by another route than the card's would sit off it by that
        # route's error (0.01 decades of E(t), several band widths). Measured: 97.6-100 %.
        inside = (lo <= own[key]) & (own[key] <= hi)
        assert np.mean(inside) >= 0.9, (name, key, np.mean(inside))
    assert np.all(np.isfinite(bands["log10_aT"]["median"]))
    if route == "least_squares":
        assert bands["references"]["card_route"] == "least_squares"
        assert bands["references"]["model_form_reference"].startswith("none")
        # no model-form reference: absent, not a zero that was never measured
        assert bands["log10_E"]["model_form_error"] is None
        assert bands["log10_E"]["total_error"] == bands["log10_E"]["discretisation_error"]
        assert np.max(bands["log10_E"]["discretisation_error"]) > 0
    else:
        assert "references" not in bands and "replicate_model" not in bands
        assert np.max(bands["log10_E"]["model_form_error"]) > 0
    if dataset_format == "master_curve":
        assert "drawn with their log10_aT_std" in bands["replicate_model"]["shift"]
        # the given factors are drawn: the bands of log10 a(T) have width
        spread = np.subtract(bands["log10_aT"]["hi_90"], bands["log10_aT"]["lo_90"])
        assert np.all(spread > 0)


@pytest.mark.slow
@pytest.mark.workflow  # starts Snakemake
def test_replicates_do_not_depend_on_batching_for_frequency_sweeps(example, monkeypatch):
    name, workdir, dataset_format, _ = example
    if dataset_format != "frequency":
        pytest.skip("one format is enough: the seeds are shared by all")
    config = run_config(workdir)
    frame = pd.read_csv(workdir / "results/segments/segments.csv")
    report = json.loads((workdir / "results/segments/ingest_report.json").read_text())
    log10_t = replicate_predictions.reduced_times((-2.0, 6.0), 5)
    common = {"seed": 11, "dataset_format": dataset_format}
    whole = replicate_runs.run_replicates(frame, report, config, log10_t, range(3), **common)
    parts = replicate_runs.run_replicates(frame, report, config, log10_t, [0, 1], **common)
    parts += replicate_runs.run_replicates(frame, report, config, log10_t, [2], **common)
    assert json.dumps(whole) == json.dumps(parts)
    assert whole[0]["card"] != whole[1]["card"]  # the replicates do differ


@pytest.mark.slow
@pytest.mark.workflow  # starts Snakemake
def test_strip_bands_and_map_of_a_least_squares_card_use_its_references(example):
    """strip_bands and tm_map on a least-squares card: the total band widens by the 4 N
    least-squares card alone, the model-form error is absent (null), not zero."""
    name, workdir, _, route = example
    if EXAMPLES[name][0] != LS_STRIPS:
        pytest.skip("the strips run on the Nafion segments with a least-squares card only")
    bands = json.loads((workdir / "results/uncertainty/strip_bands.json").read_text())
    assert bands["n_replicates"] == 2 and route == "least_squares"
    assert bands["references"]["model_form_reference"].startswith("none")
    n_card = json.loads((workdir / "results/prony/metrics.json").read_text())["n_terms_requested"]
    assert f"on {4 * n_card} grid terms" in bands["references"]["discretisation_reference"]
    t10 = bands["cases"]["tme_155"]["T_recovery_10_C"]
    assert t10["model_form_error"] is None
    assert t10["total_error"] == t10["discretisation_error"]
    assert 0.0 < t10["discretisation_error"][0] < 5.0  # a measured, finite difference
    for side, sign in (("lo", -1.0), ("hi", 1.0)):
        widened = t10[f"{side}_90"][0] + sign * t10["discretisation_error"][0]
        assert t10[f"total_{side}_90"][0] == pytest.approx(widened)
    metrics = json.loads((workdir / "results/uncertainty/strip_metrics.json").read_text())
    assert metrics["tme_155_T_recovery_10_C"]["model_form_error"] is None
    table = pd.read_csv(workdir / "results/uncertainty/tm_map.csv")
    assert len(table) == 4 and not any("model_form" in c for c in table.columns)
    error, lo = table["T_recovery_10_C_discretisation_error"], table["T_recovery_10_C_lo_90"]
    assert np.all(np.isfinite(error)) and np.all(error >= 0)
    assert np.allclose(table["T_recovery_10_C_total_lo_90"], lo - error)
