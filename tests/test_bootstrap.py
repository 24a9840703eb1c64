"""Tests of smpvisco.analysis.uncertainty: the noise model, the seeds, the bands, and the
discretisation error, against hand-built cases and the virtual specimen's truth."""

from __future__ import annotations

import tempfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import yaml

from smpvisco.analysis.uncertainty import (
    card_references,
    percentile_bands,
    replicate_noise,
    replicate_predictions,
    replicate_runs,
    total_bands,
)
from smpvisco.core.errors import InputError
from smpvisco.identification import spectrum as sp
from smpvisco.identification.chain import identify, master_curve_arrays
from smpvisco.identification.dataset import load_dataset
from smpvisco.identification.noise_model import LN10, NoiseModel
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.shift.time_domain import shift_segments
from smpvisco.synthetic import truth_file, truth_response, virtual

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def shipped():
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    options = {**config["dataset"], **config["ingest"]}
    segments, report = load_dataset(
        ROOT / "data/raw/virtual_nafion/relaxation", "segments", options
    )
    base = identify(segments, config)
    log10_t, _ = master_curve_arrays(base)
    grid = replicate_predictions.PredictionGrid.from_config(
        config, (log10_t.min(), log10_t.max()), points=200
    )
    return config, segments, report, base, grid


def noise_entry(relative_sd, absolute_sd_MPa=0.0):
    """A report's ``noise_log10E_model`` (the covariance is not used by the draws)."""
    return NoiseModel(relative_sd, absolute_sd_MPa, np.zeros((2, 2)), 10, 100).to_dict()


def hand_built():
    segments = pd.DataFrame(
        {
            "segment": [1, 1, 2, 2],
            "temperature_C": [40.0, 40.0, 60.0, 60.0],
            "time_s": [1.0, 10.0, 1.0, 10.0],
            "modulus_MPa": [100.0, 90.0, 50.0, 40.0],
            "n_samples": [1, 4, 9, 16],
        }
    )
    # relative noise only: sigma of log10 E is relative_sd / ln 10 at every modulus
    report = {
        "segments": [
            {"segment": 1, "file": "a.csv", "noise_log10E_model": noise_entry(0.02 * LN10)},
            {"segment": 2, "file": "b.csv", "noise_log10E_model": noise_entry(0.03 * LN10)},
        ]
    }
    return segments, report


def test_point_noise_is_the_file_noise_over_root_samples():
    segments, report = hand_built()
    assert replicate_noise.sample_noise(segments, report) == pytest.approx(
        [0.02, 0.01, 0.01, 0.0075]
    )


def test_point_noise_adds_the_absolute_part_at_the_points_modulus():
    # sigma^2 (ln 10)^2 = s_rel^2 + (s_abs / E)^2: at E = 50 and 40 MPa with s_rel = 0.03,
    # s_abs = 2 MPa the absolute part is 0.04 and 0.05
    segments, report = hand_built()
    report["segments"][1]["noise_log10E_model"] = noise_entry(0.03, 2.0)
    expected = np.hypot(0.03, [0.04, 0.05]) / LN10 / np.sqrt([9, 16])
    assert replicate_noise.sample_noise(segments, report)[2:] == pytest.approx(expected, rel=1e-12)


def test_missing_noise_estimate_names_the_file():
    segments, report = hand_built()
    report["segments"][1]["noise_log10E_model"] = None
    with pytest.raises(InputError, match="b.csv.*no resampling bin"):
        replicate_noise.sample_noise(segments, report)
    del report["segments"][1]["noise_log10E_model"]
    with pytest.raises(InputError, match="b.csv.*rerun the ingest step"):
        replicate_noise.sample_noise(segments, report)


def test_replicate_noise_has_the_stated_distribution():
    segments, report = hand_built()
    sigma = replicate_noise.sample_noise(segments, report)
    rng = np.random.default_rng(3)
    n = 4000
    z = np.array(
        [
            (
                np.log10(replicate_noise.replicate_segments(segments, sigma, rng)["modulus_MPa"])
                - np.log10(segments["modulus_MPa"])
            )
            / sigma
            for _ in range(n)
        ]
    )
    # standard normal per point: mean within 5 standard errors (5 / sqrt(n) = 0.08), and
    # variance within 5 standard errors of a sample variance (5 sqrt(2 / n) = 0.11)
    assert np.all(np.abs(z.mean(axis=0)) < 5 / np.sqrt(n))
    assert np.all(np.abs(z.var(axis=0) - 1) < 5 * np.sqrt(2 / n))


def test_temperature_redraw_is_one_draw_per_segment_with_the_mean_readings_error():
    # temperature_sd_C / sqrt(n_raw): the standard error of the mean of independent
    # readings; one draw per segment, after the moduli (so the moduli's draws are those of
    # a replicate without the temperature draw)
    segments, report = hand_built()
    report["segments"][0].update(temperature_sd_C=0.08, n_raw=256)
    report["segments"][1].update(temperature_sd_C=0.05, n_raw=100)
    se = replicate_noise.temperature_noise(segments, report)
    assert se == pytest.approx([0.005, 0.005, 0.005, 0.005])
    sigma = replicate_noise.sample_noise(segments, report)
    n = 4000
    rng, plain = np.random.default_rng(8), np.random.default_rng(8)
    dT = []
    for _ in range(n):
        drawn = replicate_noise.replicate_segments(segments, sigma, rng, se)
        without = replicate_noise.replicate_segments(segments, sigma, plain)
        plain.standard_normal(2)  # keep the two streams aligned
        np.testing.assert_array_equal(drawn["modulus_MPa"], without["modulus_MPa"])
        dT.append(drawn["temperature_C"].to_numpy() - segments["temperature_C"].to_numpy())
    dT = np.array(dT)
    assert np.all(dT[:, 0] == dT[:, 1]) and np.all(dT[:, 2] == dT[:, 3])
    # SD within 5 standard errors of a sample SD (5 / sqrt(2 n) = 5.6 %)
    assert dT[:, [0, 2]].std(axis=0) == pytest.approx([0.005, 0.005], rel=5 / np.sqrt(2 * n))
    assert abs(np.corrcoef(dT[:, 0], dT[:, 2])[0, 1]) < 5 / np.sqrt(n)


def test_temperature_standard_error_is_the_spread_of_the_measured_temperature():
    """The ingest's temperature_sd_C / sqrt(n_raw) against the spread of the measured segment
    temperature over independent noise realisations of the virtual acrylate (19 segments,
    read-out SD 0.08 degC): pooled over the segments, K = 12 realisations give the SD to a
    relative standard error of 1 / sqrt(2 (K - 1) 19) = 5 %; 20 % is four of them."""
    truth = ROOT / "data/reference/virtual_acrylate.yaml"
    measured, predicted = [], []
    for k in range(12):
        with tempfile.TemporaryDirectory() as tmp:
            virtual.generate(truth, tmp, seed=500 + k)
            segments, report = load_dataset(Path(tmp) / "relaxation", "segments", {})
        first = segments.drop_duplicates("segment")
        measured.append(first["temperature_C"].to_numpy())
        predicted.append(replicate_noise.temperature_noise(first, report))
    spread = np.sqrt(np.mean(np.var(measured, axis=0, ddof=1)))
    model = np.sqrt(np.mean(np.square(predicted)))
    assert spread == pytest.approx(model, rel=0.2)


def test_replicate_factors_are_carried_to_the_data_temperatures():
    # a replicate whose segments were drawn 0.01 degC off: its factors move along its own
    # shift function to the data's temperatures; the reference segment's 0 becomes
    # f(T) - f(T*)
    segments, report = hand_built()
    for entry in report["segments"]:
        entry.update(temperature_sd_C=0.1, n_raw=100)
    model = replicate_noise.ReplicateModel.of(segments, report)
    f = ShiftFunction.arrhenius(250e3, 40.0)
    result = SimpleNamespace(shift=SimpleNamespace(shift_function=f))
    prediction = {"segment": ["1", "2"], "temperature_C": [40.01, 59.99], "log10_aT": [0.0, -1.5]}
    carried = model.at_data_temperatures(prediction, result)
    assert carried["temperature_C"] == [40.0, 60.0]
    expected = [f.log10a(40.0) - f.log10a(40.01), -1.5 + f.log10a(60.0) - f.log10a(59.99)]
    assert carried["log10_aT"] == pytest.approx(expected, rel=1e-12)
    assert carried["log10_aT"][0] > 0  # colder by 0.01 degC than drawn: a larger shift


def test_replicates_start_from_the_data_shift_which_reproduces_the_data(shipped):
    # the data's own chain factors as the start give the data's factors bit for bit (the
    # scan only chooses Newton's start, and Newton converges to the same root)
    config, segments, report, base, _ = shipped
    start = replicate_noise.ReplicateModel.of(segments, report).replicate_config(config)[
        "mastercurve"
    ]
    again = shift_segments(segments, **start)
    pd.testing.assert_frame_equal(again.factors, base.shift.factors)


def test_a_glassy_replicate_stays_in_the_data_minimum():
    """Virtual acrylate, noise seed 1004: the 40 degC segment changes by 0.005 decades of
    log10 E over its record. The data's scan puts its factor 0.07 decades below the truth
    (5.24); a replicate's scan, with twice the data's noise variance about the truth,
    finds the edge of the overlap range 1.5 decades off, and started from the data's
    shifts it stays within the data's minimum (its spread there is a few hundredths)."""
    truth = ROOT / "data/reference/virtual_acrylate.yaml"
    with tempfile.TemporaryDirectory() as tmp:
        virtual.generate(truth, tmp, seed=1004)
        segments, report = load_dataset(Path(tmp) / "relaxation", "segments", {})
    section = {"T_ref": 85.0, "selected_fit": "best"}
    data = shift_segments(segments, **section).factors["log10_aT"].iloc[0]
    model = replicate_noise.ReplicateModel.of(segments, report)
    started = model.replicate_config({"mastercurve": section})["mastercurve"]
    sample, _ = model.draw(np.random.default_rng([11, 2]))
    scanned = shift_segments(sample, **section).factors["log10_aT"].iloc[0]
    kept = shift_segments(sample, **started).factors["log10_aT"].iloc[0]
    assert abs(scanned - data) > 1.0  # the failure this guards against
    assert abs(kept - data) < 0.2


def test_replicates_do_not_depend_on_batching(shipped):
    config, segments, report, _, grid = shipped
    together = replicate_runs.run_replicates(
        segments, report, config, grid.log10_t, range(3), seed=11
    )
    split = replicate_runs.run_replicates(
        segments, report, config, grid.log10_t, range(0, 1), seed=11
    )
    split += replicate_runs.run_replicates(
        segments, report, config, grid.log10_t, range(1, 3), seed=11
    )
    assert together == split


def test_percentile_bands_on_known_samples():
    replicates = [
        {key: [float(v)] for key in percentile_bands.ARRAY_KEYS} | {"scalars": {"x": float(v)}}
        for v in range(101)
    ]
    band = percentile_bands.bands(replicates, levels=(0.9,))
    # quantile p of the 101 values 0..100 at the position p (101 + 1) (1-based): the
    # 5.1-th value is 4.1, the 96.9-th is 95.9
    assert band["log10_E"]["median"] == [50.0]
    assert band["log10_E"]["lo_90"] == pytest.approx([4.1])
    assert band["scalar:x"]["hi_90"] == pytest.approx([95.9])


def test_bands_need_two_replicates():
    with pytest.raises(InputError, match="at least 2"):
        percentile_bands.bands([{"scalars": {}}])


def test_bootstrap_spread_of_shift_factors_matches_the_linearised_uncertainty(shipped):
    """Two routes to the noise-induced spread of log10 a(T): the shift step's own
    linearised sigma (tts), with the temperature read-out's part (the slope of the shift
    function times the standard error of the segment temperature) added in quadrature, and
    the bootstrap. With R = 40 the bootstrap standard deviation has a relative standard
    error of 1/sqrt(2 R) = 11 %; the band 0.6..1.6 allows that four times over plus the
    linearisation. Checked below T_ref: above it (the flow region) the bootstrap spread is
    about twice the linearised sigma on the shipped data, a finding reported with the
    coverage, not a tolerance to widen."""
    config, segments, report, base, grid = shipped
    draws = replicate_runs.run_replicates(segments, report, config, grid.log10_t, range(40), seed=5)
    spread = np.std([d["log10_aT"] for d in draws], axis=0, ddof=1)
    factors = base.shift.factors
    T = factors["temperature_C"].to_numpy()
    f = base.shift.shift_function
    slope = (f.log10a(T + 0.01) - f.log10a(T - 0.01)) / 0.02
    first = segments.drop_duplicates("segment").set_index(segments["segment"].unique())
    se_T = replicate_noise.temperature_noise(first.loc[factors["segment"]], report)
    sigma = np.hypot(factors["log10_aT_std"].to_numpy(), slope * se_T)
    below = T < config["mastercurve"]["T_ref"] - 1
    ratio = spread[below] / sigma[below]
    assert np.all((ratio > 0.6) & (ratio < 1.6)), ratio


def test_discretisation_error_estimate_matches_the_true_card_error(shipped):
    """The refined card (NNLS staircase, 4x the terms) stands in for the truth: on the
    virtual specimen the estimated error of E(t) must be of the size of |card - truth|
    and above it almost everywhere (measured: RMS 0.0119 vs 0.0097 decades, above at 94 %
    of the points). The RMS ratio band 0.8..1.6 catches an estimate off by a factor of
    1.6 either way of the true size; 85 % catches an envelope that misses the ripple."""
    config, _, _, base, grid = shipped
    log10_t, log10_E = master_curve_arrays(base)
    refined = card_references.refined_card(
        log10_t, log10_E, base.shift.shift_function, base.poly, config, 4
    )
    assert len(refined.tau) > 3 * len(base.series.tau)
    estimate = np.asarray(total_bands.card_difference(base.series, refined, grid)["log10_E"])
    spec = truth_file.load_truth(ROOT / "data/reference/virtual_nafion.yaml")
    t = 10.0**grid.log10_t
    T_ref = config["mastercurve"]["T_ref"]
    true_error = np.abs(
        np.log10(base.series.relaxation_modulus(t))
        - np.log10(truth_response.relaxation_modulus(spec, t, T=T_ref))
    )
    ratio = np.sqrt(np.mean(estimate**2) / np.mean(true_error**2))
    assert 0.8 < ratio < 1.6, ratio
    assert np.mean(estimate >= true_error) > 0.85
    same = total_bands.card_difference(base.series, base.series, grid)["log10_E"]
    assert same == [0.0] * len(t)


def test_total_band_contains_the_noise_band(shipped):
    config, segments, report, base, grid = shipped
    draws = replicate_runs.run_replicates(segments, report, config, grid.log10_t, range(4), seed=2)
    draws = [replicate_predictions.with_sweep(d, grid) for d in draws]
    n = grid.log10_t.size
    discretisation = {"log10_E": np.r_[np.full(n - 1, 0.01), 0.0].tolist()}
    model_form = {"log10_E": np.r_[np.full(n - 1, 0.005), 0.02].tolist()}
    band = total_bands.with_total_bands(
        percentile_bands.bands(draws, levels=(0.9,)), discretisation, model_form
    )
    lo, hi = np.array(band["log10_E"]["lo_90"]), np.array(band["log10_E"]["hi_90"])
    # widened by the larger of the two errors, point by point (not by their sum)
    widen = np.r_[np.full(n - 1, 0.01), 0.02]
    assert np.allclose(np.array(band["log10_E"]["total_lo_90"]), lo - widen)
    assert np.allclose(np.array(band["log10_E"]["total_hi_90"]), hi + widen)
    assert band["log10_E"]["model_form_error"] == model_form["log10_E"]
    # no discretisation error on the shift factors: total band = noise band
    assert band["log10_aT"]["total_lo_90"] == band["log10_aT"]["lo_90"]


@pytest.mark.slow
def test_least_squares_card_is_the_model_form_reference_for_T10_at_155(shipped):
    """The finding behind the model-form error (docs/uncertainty.md). On the EXACT master
    curve with the TRUE shift function (no noise, no shift error), the 28-term staircase
    recovers T10 at Td = 155 degC 0.86 degC below the dense truth card, and the refined card
    (NNLS, 112 terms) still 0.17 below; the least-squares card of the same curve is 0.02
    off. Bounds: the staircase more than 0.5 degC off (it would fail if the error came from
    noise or shift, which this curve does not have); the least-squares card within 0.1 degC
    (5x its measured error, far below the staircase's); the refined card between them."""
    from smpvisco.analysis.uncertainty.strip_bands import strip_predictions
    from smpvisco.identification.shift.function import ShiftFunction
    from smpvisco.identification.spectrum import fit_log_polynomial
    from smpvisco.identification.staircase import prony_from_config
    from smpvisco.mechanics.protocols import protocols_from_config

    config, _, _, base, _ = shipped
    spec = truth_file.load_truth(ROOT / "data/reference/virtual_nafion.yaml")
    T_ref = config["mastercurve"]["T_ref"]
    coefficients = list(spec.shift.coefficients)
    coefficients[-1] -= float(spec.shift.log10a(T_ref))  # a(T_ref) = 1, as identified
    shift = ShiftFunction.polynomial(coefficients)
    log10_t, _ = master_curve_arrays(base)
    log10_E = np.log10(truth_response.relaxation_modulus(spec, 10.0**log10_t, T=T_ref))
    poly = fit_log_polynomial(log10_t, log10_E, config["spectrum"]["polynomial_order"])
    family = config["protocols"]["temperature_memory"]
    cases = [c for c in family["cases"] if c["name"] == "tme_155"]
    protocols = protocols_from_config({"temperature_memory": {**family, "cases": cases}})
    settings = {"step_control": {}, "metrics": config["recovery"]["metrics"]}

    def T10(card: dict) -> float:
        return strip_predictions(card, protocols, settings)["cases"]["tme_155"]["T_recovery_10_C"]

    master = (log10_t, log10_E, shift, poly)
    staircase = prony_from_config(
        *master[:3], T_ref, config["prony"], config["spectrum"], poly=poly
    )
    truth = T10(truth_response.dense_prony(spec, config["recovery"]["virtual"]["n_branches"]))
    errors = {
        "staircase": T10(staircase.series.to_dict()) - truth,
        "refined": T10(card_references.refined_card(*master, config, 4).to_dict()) - truth,
        "least_squares": T10(card_references.least_squares_card(*master, config).to_dict()) - truth,
    }
    assert errors["staircase"] < -0.5, errors
    assert abs(errors["least_squares"]) < 0.1, errors
    assert abs(errors["least_squares"]) < abs(errors["refined"]) < abs(errors["staircase"])


def test_spectrum_band_brackets_the_pipelines_spectrum(shipped):
    """Two routes to H(tau) of the shipped data: the bootstrap's replicates (each its own
    polynomial) and the spectrum step's function on the data's polynomial. The noise moves
    the polynomial little, so the data's H must lie inside the replicates' range where
    both are defined; 12 replicates: a point outside all of them has probability about
    2 / 13 for a calibrated spread, so the check asks for 80 % of the points."""
    config, segments, report, base, grid = shipped
    draws = replicate_runs.run_replicates(segments, report, config, grid.log10_t, range(12), seed=3)
    stack = np.array([d["log10_H"] for d in draws], dtype=float)
    cfg = config["spectrum"]
    point = sp.log10_cumulative_on(
        sp.schwarzl_staverman_spectrum(
            base.poly, base.series.E_eq, cfg["grid_points_per_decade"], cfg["ss_method"]
        ),
        grid.log10_t,
    )
    defined = np.isfinite(point) & np.all(np.isfinite(stack), axis=0)
    assert defined.mean() > 0.8  # t / b beyond the span's top only
    lo, hi = stack[:, defined].min(axis=0), stack[:, defined].max(axis=0)
    inside = (lo <= point[defined]) & (point[defined] <= hi)
    assert inside.mean() > 0.8, inside.mean()
    band = percentile_bands.bands(draws, levels=(0.9,))
    assert "log10_H" in band and len(band["log10_H"]["median"]) == grid.log10_t.size
