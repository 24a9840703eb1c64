"""Tests of the coverage modules (smpvisco.analysis.uncertainty.coverage_*): the judging of
bands against truth, on hand-built bands with known answers, and one small realisation end
to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers.specimens import PERTURBATION
from helpers.workflow import SNAKEMAKE, make_workdir

from smpvisco.analysis.uncertainty import (
    coverage_judging,
    coverage_realisations,
    coverage_statistics,
    coverage_tables,
    percentile_bands,
)
from smpvisco.identification.shift.law_crossval import CROSS_VALIDATED_LAWS

ROOT = Path(__file__).resolve().parents[1]


def band(lo, hi, total_lo=None, total_hi=None):
    return {
        "lo_90": lo,
        "hi_90": hi,
        "total_lo_90": total_lo if total_lo is not None else lo,
        "total_hi_90": total_hi if total_hi is not None else hi,
    }


def test_judge_counts_inside_and_leaves_out_zero_width_bands():
    bands = {"q": band([0.0, 0.0, 1.0], [1.0, 0.0, 2.0], total_lo=[-1, 0, 0], total_hi=[1, 0, 3])}
    covered = coverage_judging.judge(bands, {"q": [0.5, 0.0, 0.5]}, levels=(0.9,))["q"]
    assert covered["noise_90"] == [True, None, False]
    assert covered["total_90"] == [True, None, True]


def test_coverage_table_is_the_fraction_over_realisations():
    realisations = [
        {"replicates": 5, "covered": {"q": {"noise_90": [True, None, False]}}},
        {"replicates": 5, "covered": {"q": {"noise_90": [False, None, False]}}},
        {"replicates": 5, "covered": {"q": {"noise_90": [True, None, True]}}},
    ]
    errors = ([0.1, 0, -0.2], [-0.3, 0, 0.4], [0.0, 0, 0.1])
    for r, error in zip(realisations, errors, strict=True):
        r["point_error"] = {"q": error}
    (row,) = coverage_tables.coverage_table(realisations)
    assert row["K"] == 3 and row["R"] == 5 and row["points"] == 2
    assert row["coverage_mean"] == pytest.approx((2 / 3 + 1 / 3) / 2)
    assert row["coverage_min"] == pytest.approx(1 / 3)
    assert row["coverage_max"] == pytest.approx(2 / 3)
    metrics = coverage_tables.coverage_metrics([row])
    assert metrics["q_noise_90_mean"] == pytest.approx(0.5)


def test_clopper_pearson_matches_its_closed_forms_and_the_binomial_tails():
    from scipy.stats import binom

    # k = n and k = 0 have closed forms: lo = (alpha/2)^(1/n), hi = 1 - (alpha/2)^(1/n)
    assert coverage_statistics.clopper_pearson(20, 20) == pytest.approx((0.025 ** (1 / 20), 1.0))
    assert coverage_statistics.clopper_pearson(0, 50) == pytest.approx((0.0, 1 - 0.025 ** (1 / 50)))
    # inside, each limit is the p at which the binomial tail beyond k is alpha/2
    lo, hi = coverage_statistics.clopper_pearson(16, 20)
    assert binom.sf(15, 20, lo) == pytest.approx(0.025, rel=1e-9)
    assert binom.cdf(16, 20, hi) == pytest.approx(0.025, rel=1e-9)


def test_verdicts_of_a_calibrated_90_band_at_K_20():
    # 20/20 (probability 0.9^20 = 0.12 for a calibrated band): outside the range but the
    # exact interval (0.83, 1) contains 0.90
    row = coverage_tables.coverage_row(np.ones((20, 1)), 90)
    assert row["covered"] == 20 and row["interval_method"] == "Clopper-Pearson"
    assert row["verdict"].startswith("consistent with 0.90") and "outside 80-97 %" in row["verdict"]
    assert coverage_tables.coverage_row(np.r_[np.ones(16), np.zeros(4)][:, None], 90)[
        "verdict"
    ] == ("inside 80-97 %")
    # 12/20: interval (0.36, 0.81) excludes 0.90
    assert coverage_tables.coverage_row(np.r_[np.ones(12), np.zeros(8)][:, None], 90)[
        "verdict"
    ] == ("inconsistent")
    # a 95 % band has no range: only the interval is judged
    assert coverage_tables.coverage_row(np.ones((20, 1)), 95)["verdict"].startswith(
        "consistent with 0.95"
    )


def test_curve_interval_resamples_realisations_not_points():
    rng = np.random.default_rng(3)
    # 40 realisations x 30 points, every point of a realisation judged alike (fully
    # correlated): the interval must be as wide as for 40 binomial trials, not 1200
    per_realisation = rng.random(40) < 0.9
    hits = np.repeat(per_realisation[:, None].astype(float), 30, axis=1)
    row = coverage_tables.coverage_row(hits, 90)
    assert row["interval_method"] == "bootstrap over realisations"
    assert row["covered"] == pytest.approx(per_realisation.sum())
    p = per_realisation.mean()
    # the percentile bootstrap of a mean of K Bernoulli draws has a half-width close to
    # 1.96 sqrt(p (1 - p) / K); 25 % covers the discreteness of 40 draws
    expected = 1.96 * np.sqrt(p * (1 - p) / 40)
    half = (row["interval_hi"] - row["interval_lo"]) / 2
    assert half == pytest.approx(expected, rel=0.25)


def _fake_realisations(rng, *, K, error_sd, bootstrap_sd):
    out = []
    for _ in range(K):
        error = 0.3 + error_sd * rng.standard_normal(10)  # a bias plus noise
        replicates = (1.0 + bootstrap_sd * rng.standard_normal(10)).tolist()
        # the 90 % half-width of 30 replicate draws at each of the 10 points
        draws = bootstrap_sd * rng.standard_normal((30, 10))
        lo, hi = np.quantile(draws, [0.05, 0.95], axis=0, method=percentile_bands.QUANTILE_METHOD)
        half = (hi - lo) / 2
        out.append(
            {
                "replicates": 30,
                "point_error": {"q": error.tolist()},
                "band_halfwidth_90": {"q": half.tolist()},
                "strip_values": {
                    "c": {"truth": 0.0, "card": float(error[0]), "replicates": replicates}
                },
            }
        )
    return out


def test_dispersion_ratio_is_one_when_the_bootstrap_spread_is_the_noise_spread():
    rng = np.random.default_rng(4)
    calibrated = coverage_tables.dispersion_table(
        _fake_realisations(rng, K=400, error_sd=0.01, bootstrap_sd=0.01)
    )
    under = coverage_tables.dispersion_table(
        _fake_realisations(rng, K=400, error_sd=0.02, bootstrap_sd=0.01)
    )
    # K = 400: the SD's relative standard error is 1 / sqrt(2 * 399) = 3.5 %, the pooled
    # within-realisation spread of 400 is known to 1.5 %: 0.07 is 2 standard errors of
    # the one-point strip row (fixed seed). Without the small-sample scale the half-widths
    # of 30 draws would read 10 % narrow and the ratio 1.10.
    for row in calibrated:
        assert row["ratio_median"] == pytest.approx(1.0, abs=0.07), row
    for row in under:
        assert row["ratio_median"] == pytest.approx(2.0, abs=0.3), row
    # the bias of 0.3 against a noise SD of 0.01
    assert calibrated[0]["bias_median"] == pytest.approx(30, rel=0.15)


@pytest.mark.slow
def test_one_realisation_runs_and_judges_every_quantity():
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    result = coverage_realisations.realisation(
        ROOT / "data/reference/virtual_nafion.yaml", config, 123, replicates=3, bootstrap_seed=1
    )
    assert set(result["covered"]) == {"log10_aT", "log10_E", "storage_MPa", "tan_delta"}
    # the replicates redraw the segments' temperatures, so even the reference segment's
    # shift factor has a band and is judged: no point is left out
    assert result["covered"]["log10_aT"]["noise_90"].count(None) == 0
    # the truth of a new realisation differs from the shipped data's identification by
    # the identification error, which is of the order of the shipped one (0.1 decade)
    assert np.max(np.abs(result["point_error"]["log10_aT"])) < 0.1
    # the bands judged are the workflow's (combined_bands): the shift step's model-form
    # record reaches them, and where the law's sigma is positive E' and tan d are widened
    # by it, so that their total margin is at least the noise margin
    law = result["shift_law"]
    assert law is not None and law["law"] in CROSS_VALIDATED_LAWS
    assert law["max_law_sigma"] >= law["model_form_sigma"] >= 0
    if law["max_law_sigma"] > 0:
        assert set(result["shift_law_error"]) == {"storage_MPa", "tan_delta"}
        for key in ("storage_MPa", "tan_delta"):
            noise = np.array(result["margin"][key]["noise_90"], dtype=float)
            total = np.array(result["margin"][key]["total_90"], dtype=float)
            assert np.all(total >= noise - 1e-12)


def test_calibrated_percentile_coverage_matches_the_order_statistics():
    # n = 19, 90 %: the quantiles at p (n + 1) fall on order statistics 1 and 19, and a new
    # draw lies between the j-th and (n+1-j)-th of n with probability (n + 1 - 2j) / (n + 1),
    # whatever the distribution: exactly 0.90; 0.004 is 4 Monte Carlo standard errors
    assert coverage_statistics.calibrated_percentile_coverage(19, 0.9) == pytest.approx(
        18 / 20, abs=0.004
    )
    # n = 39, 95 %: order statistics 1 and 39, exactly 0.95
    assert coverage_statistics.calibrated_percentile_coverage(39, 0.95) == pytest.approx(
        38 / 40, abs=0.004
    )
    # n = 199, 90 %: order statistics 10 and 190
    assert coverage_statistics.calibrated_percentile_coverage(
        199, 0.9, draws=20_000
    ) == pytest.approx(
        181 / 200,
        abs=0.009,  # 4 standard errors of 20,000 draws
    )
    # n = 10, 90 %: the positions 0.55 and 10.45 lie outside the draws, the band stops at
    # the extremes (order statistics 1 and 10): 9 / 11, the most 10 draws can give
    assert coverage_statistics.calibrated_percentile_coverage(10, 0.9) == pytest.approx(
        9 / 11, abs=0.004
    )


def test_dispersion_pools_realisations_whose_noise_differs():
    # half the realisations have three times the noise of the others (the local
    # sensitivity of the chain differs from one data set to the next): the estimate's
    # spread is the RMS of the two, sqrt(5) = 2.24 times the smaller, which a median of
    # the within-realisation spreads would not see (ratio 1.58 instead of 1)
    rng = np.random.default_rng(5)
    quiet = _fake_realisations(rng, K=400, error_sd=0.01, bootstrap_sd=0.01)
    loud = _fake_realisations(rng, K=400, error_sd=0.03, bootstrap_sd=0.03)
    for row in coverage_tables.dispersion_table(quiet + loud):
        assert row["ratio_median"] == pytest.approx(1.0, abs=0.07), row


def test_each_realisation_draws_its_own_replicates():
    # a shared bootstrap seed gives every realisation the same R draws: their bands share
    # one sampling error and the K judgements are not independent
    section = {"seed": 1000, "bootstrap_seed": 7}
    seeds = [coverage_realisations.realisation_seeds(section, k) for k in range(50)]
    assert seeds[3] == (1003, 10)
    assert len({noise for noise, _ in seeds}) == len({boot for _, boot in seeds}) == 50


@pytest.mark.slow
@pytest.mark.workflow  # starts Snakemake
def test_coverage_of_a_least_squares_card_on_the_data_span(tmp_path):
    # the virtual acrylate: least-squares card, dma range null (the data's span), no strips
    import json
    import subprocess

    import pandas as pd

    workdir = make_workdir(tmp_path / "run")
    small = workdir / "small.yaml"
    small.write_text(
        json.dumps({"uncertainty": {"coverage": {"realisations": 2, "replicates": 4}}})
    )
    configs = ["tests/config.virtual_acrylate.yaml", str(small)]
    run = subprocess.run(
        [SNAKEMAKE, "-j2", "coverage", "--configfile", *configs],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=1200,
    )
    assert run.returncode == 0, run.stderr[-4000:]
    grids = [
        json.loads((workdir / f"results/coverage/realisation_{k}.json").read_text())["grid"]
        for k in (0, 1)
    ]
    # one sweep grid for every realisation although each one's measured temperatures
    # differ (the times follow each realisation's master-curve span, as for the Nafion)
    assert grids[0]["temperatures_C"] == grids[1]["temperatures_C"]
    assert grids[0]["temperatures_C"][0] == 40.0 and grids[0]["temperatures_C"][-1] == 130.0
    table = pd.read_csv(workdir / "results/coverage/coverage.csv")
    assert set(table["quantity"]) == {"log10_aT", "log10_E", "storage_MPa", "tan_delta"}
    assert (table["K"] == 2).all() and table["coverage_mean"].between(0, 1).all()


def _bias_records(rng, *, K, bias, widen, truths="fixed"):
    """Realisations of a card whose error is a constant bias plus unit normal noise.

    Per point: card - truth = bias + z (z standard normal, independent), the noise band
    card +- 1.645 (the calibrated 90 % band of unit noise), the total band widened by
    ``widen``. Built through :func:`coverage_judging.judge` and
    :func:`coverage_judging.band_margins`, as a realisation is.
    """
    bias, widen = np.asarray(bias, dtype=float), np.asarray(widen, dtype=float)
    out = []
    for _ in range(K):
        error = bias + rng.standard_normal(bias.size)
        band_ = band(error - 1.645, error + 1.645, error - 1.645 - widen, error + 1.645 + widen)
        truth = {"q": np.zeros(bias.size)}
        out.append(
            {
                "truths": truths,
                "replicates": 30,
                "covered": coverage_judging.judge({"q": band_}, truth, levels=(0.9,)),
                "margin": coverage_judging.band_margins({"q": band_}, truth, levels=(0.9,)),
                "point_error": {"q": error.tolist()},
                "total_error": {"q": widen.tolist()},
            }
        )
    return out


def test_bias_in_noise_sds_classifies_a_constant_bias_and_pure_noise():
    rng = np.random.default_rng(11)
    errors = np.array([0.0, 1.0, 5.0]) + rng.standard_normal((2000, 3))
    bias = coverage_statistics.bias_in_noise_sds(errors)
    # |median| / SD: 0, 1 and 5 with standard errors below 0.03 at K = 2000
    assert bias == pytest.approx([0.0, 1.0, 5.0], abs=0.1)
    assert list(bias > coverage_statistics.BIAS_DOMINATED_SD) == [False, False, True]
    # a point fixed by construction (the reference segment's shift) is not classified
    assert np.isnan(coverage_statistics.bias_in_noise_sds(np.zeros((5, 1))))[0]


def test_margin_is_the_bounds_slack_and_zero_exactly_where_covered():
    # a total band centred on the card: margin = total_error + half-width - |error|
    error, widen = np.array([0.5, -3.0, 4.0]), np.array([1.0, 1.0, 1.0])
    band_ = band(error - 1.645, error + 1.645, error - 1.645 - widen, error + 1.645 + widen)
    truth = {"q": np.zeros(3)}
    margin = coverage_judging.band_margins({"q": band_}, truth, levels=(0.9,))["q"]["total_90"]
    assert margin == pytest.approx(widen + 1.645 - np.abs(error))
    covered = coverage_judging.judge({"q": band_}, truth, levels=(0.9,))["q"]["total_90"]
    assert covered == [m >= 0 for m in margin] == [True, False, False]


def test_bound_columns_of_a_constant_bias_plus_noise_match_the_normal_distribution():
    from scipy.stats import norm

    K = 2000
    rng = np.random.default_rng(12)
    # point 0: no bias, no widening (noise-dominated: a coverage); points 1, 2: bias 5 SD,
    # widened by 6 (the bound holds when 5 + z <= 7.645: Phi(2.645) = 0.996 each)
    curve = _bias_records(rng, K=K, bias=[0.0, 5.0, 5.0], widen=[0.0, 6.0, 6.0])
    rows = {row["band"]: row for row in coverage_tables.coverage_table(curve)}
    total, noise = rows["total_90"], rows["noise_90"]
    assert total["bias_dominated_points"] == 2 and total["regime"] == "bias-dominated"
    # binomial standard errors at K = 2000: 0.0067 at 0.90, 0.0014 at 0.996; 4 of them
    assert total["noise_dominated_coverage"] == pytest.approx(0.90, abs=0.027)
    assert total["bound_holds"] / K == pytest.approx(norm.cdf(2.645), abs=0.006)
    # both bias points at once (independent noise): Phi(2.645)^2
    assert total["bound_holds_everywhere"] / K == pytest.approx(norm.cdf(2.645) ** 2, abs=0.008)
    # median |5 + z| / 6 = 5 / 6 (z symmetric, 5 + z > 0); its standard error is 0.005
    assert total["tightness_median"] == pytest.approx(5 / 6, abs=0.02)
    worst = max(np.max(np.abs(r["point_error"]["q"][1:])) for r in curve)
    assert total["margin_min"] == pytest.approx(7.645 - worst)
    assert total["verdict"].startswith(f"bound holds in {total['bound_holds']:.1f}/{K}")
    assert noise["verdict"] == coverage_tables.NO_BOUND_VERDICT
    assert np.isnan(noise["bound_holds"])


def test_a_tight_bound_holds_as_often_as_the_noise_lets_it():
    from scipy.stats import norm

    K = 2000
    # one point, bias 5 SD, widened by 4: covered when 5 + z <= 5.645, Phi(0.645) = 0.74
    records = _bias_records(np.random.default_rng(13), K=K, bias=[5.0], widen=[4.0])
    row = {r["band"]: r for r in coverage_tables.coverage_table(records)}["total_90"]
    assert row["bound_holds"] == row["covered"]  # one point: the count of covering realisations
    assert row["bound_holds"] / K == pytest.approx(norm.cdf(0.645), abs=0.04)  # 4 SE
    assert row["tightness_median"] == pytest.approx(5 / 4, abs=0.03)  # SE 0.007
    assert row["margin_min"] < 0
    assert row["verdict"] == (
        f"bound holds in {row['bound_holds']}/{K} (tightness {row['tightness_median']:.2f})"
    )
    metrics = coverage_tables.coverage_metrics(coverage_tables.coverage_table(records))
    assert metrics["q_total_90_bound_holds"] == row["bound_holds"]
    assert metrics["q_bias_dominated_points"] == 1


def test_an_ensemble_of_truths_keeps_the_coverage_verdict():
    # the same judgements over an ensemble of truths are frequencies: no bound verdict
    records = _bias_records(np.random.default_rng(14), K=50, bias=[5.0], widen=[4.0])
    for record in records:
        record["truths"] = "ensemble"
    rows = {r["band"]: r for r in coverage_tables.coverage_table(records)}
    assert rows["total_90"]["truths"] == "ensemble"
    for row in rows.values():
        assert row["verdict"] == coverage_statistics.verdict(
            row["coverage_mean"], (row["interval_lo"], row["interval_hi"]), 90
        )
    # a noise-dominated row of one truth keeps it too
    noisy = _bias_records(np.random.default_rng(15), K=50, bias=[0.0], widen=[0.0])
    row = {r["band"]: r for r in coverage_tables.coverage_table(noisy)}["noise_90"]
    assert row["regime"] == "noise-dominated" and not row["verdict"].startswith("bound")


@pytest.mark.parametrize(
    "name", ["virtual_nafion", "virtual_acrylate", "virtual_wlf", "virtual_kinked"]
)
def test_perturbed_truth_is_deterministic_decreasing_and_keeps_a_positive_spectrum(name):
    from smpvisco.synthetic import truth_ensemble, truth_file, truth_response

    spec = truth_file.load_truth(ROOT / f"data/reference/{name}.yaml")
    draws = [truth_ensemble.perturbed_truth(spec, PERTURBATION, k) for k in range(4)]
    again = truth_ensemble.perturbed_truth(spec, PERTURBATION, 2)
    assert truth_ensemble.truth_parameters(again) == truth_ensemble.truth_parameters(draws[2])
    assert truth_ensemble.truth_parameters(draws[0]) != truth_ensemble.truth_parameters(draws[1])
    T = truth_ensemble.visited_temperatures(spec)
    tau = np.logspace(-25, 15, 81)
    for drawn in draws:
        weights = [p.weight for p in drawn.processes]
        assert sum(weights) == pytest.approx(1.0, abs=1e-12) and min(weights) > 0
        assert min(p.width_decades for p in drawn.processes) > 0 and drawn.E_inf > 0
        assert np.all(np.diff(truth_response.cumulative_spectrum(drawn, tau)) <= 0)
        assert np.all(drawn.shift.dlog10a_dT(T) < 0)
        # the shift is scaled relative to T_ref: one factor at every temperature
        away = np.abs(T - spec.T_ref) > 1
        ratio = (drawn.shift.log10a(T[away]) - drawn.shift.log10a(spec.T_ref)) / (
            spec.shift.log10a(T[away]) - spec.shift.log10a(spec.T_ref)
        )
        assert np.ptp(ratio) < 1e-9
        # protocol, noise and E_neq_total are the shipped specimen's
        assert (drawn.protocol, drawn.noise, drawn.E_neq_total) == (
            spec.protocol,
            spec.noise,
            spec.E_neq_total,
        )
    if spec.shift.kind == "polynomial":  # the cubic keeps a(T_ref) itself
        assert draws[0].shift.log10a(spec.T_ref) == pytest.approx(spec.shift.log10a(spec.T_ref))


def test_perturbed_truth_without_spread_is_the_truth_and_rejects_rising_shifts():
    from dataclasses import replace

    from smpvisco.identification.shift.function import ShiftFunction
    from smpvisco.synthetic import truth_ensemble, truth_file

    spec = truth_file.load_truth(ROOT / "data/reference/virtual_nafion.yaml")
    still = dict.fromkeys(PERTURBATION, 0.0) | {"seed": 1}
    same = truth_ensemble.perturbed_truth(spec, still, 0)
    assert (
        truth_ensemble.truth_parameters(same)["processes"]
        == truth_ensemble.truth_parameters(spec)["processes"]
    )
    assert same.E_inf == spec.E_inf
    assert same.shift.log10a(100.0) == pytest.approx(spec.shift.log10a(100.0), abs=1e-12)
    # a shift spread of 2: 1 + 2 z <= 0 for z <= -0.5, 31 % of draws, all redrawn
    wild = still | {"shift_relative_sd": 2.0}
    T = truth_ensemble.visited_temperatures(spec)
    factors = []
    for k in range(20):
        drawn = truth_ensemble.perturbed_truth(spec, wild, k)
        assert np.all(drawn.shift.dlog10a_dT(T) < 0)
        factors.append(drawn.shift.coefficients[0] / spec.shift.coefficients[0])
    assert min(factors) > 0
    # a shift that rises somewhere over the visited temperatures is never accepted
    rising = replace(spec, shift=ShiftFunction.polynomial([0.001, -0.25, 10.0]))
    with pytest.raises(ValueError, match="no draw"):
        truth_ensemble.perturbed_truth(rising, still, 0, max_draws=3)


def test_realisation_truth_fixed_is_the_file_and_ensemble_draws_per_realisation():
    from smpvisco.synthetic import truth_ensemble, truth_file

    path = ROOT / "data/reference/virtual_nafion.yaml"
    fixed = {"truths": "fixed", "truth_perturbation": PERTURBATION}
    assert coverage_realisations.realisation_truth(path, fixed, 3) == truth_file.load_truth(path)
    ensemble = {**fixed, "truths": "ensemble"}
    assert coverage_realisations.realisation_truth(
        path, ensemble, 3
    ) == truth_ensemble.perturbed_truth(truth_file.load_truth(path), PERTURBATION, 3)


@pytest.mark.slow
@pytest.mark.workflow  # starts Snakemake
def test_an_ensemble_of_truths_runs_through_the_rules(tmp_path):
    # the virtual acrylate (least-squares card, no strips, about 10 s per realisation):
    # each realisation draws its own truth, recorded beside its judgements
    import json
    import subprocess

    import pandas as pd

    from smpvisco.synthetic import truth_ensemble, truth_file

    workdir = make_workdir(tmp_path / "run")
    small = workdir / "small.yaml"
    section = {"realisations": 2, "replicates": 3, "truths": "ensemble"}
    small.write_text(json.dumps({"uncertainty": {"coverage": section}}))
    run = subprocess.run(
        [SNAKEMAKE, "-j2", "coverage", "--configfile", "tests/config.virtual_acrylate.yaml"]
        + [str(small)],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=1200,
    )
    assert run.returncode == 0, run.stderr[-4000:]
    config = yaml.safe_load((ROOT / "workflow/schemas/config.schema.yaml").read_text())
    schema = config["properties"]["uncertainty"]["properties"]["coverage"]["properties"]
    defaults = {k: v["default"] for k, v in schema["truth_perturbation"]["properties"].items()}
    spec = truth_file.load_truth(ROOT / "data/reference/virtual_acrylate.yaml")
    for k in (0, 1):
        record = json.loads((workdir / f"results/coverage/realisation_{k}.json").read_text())
        assert record["truths"] == "ensemble"
        drawn = truth_ensemble.perturbed_truth(spec, defaults, k)
        assert record["truth"] == json.loads(json.dumps(truth_ensemble.truth_parameters(drawn)))
    table = pd.read_csv(workdir / "results/coverage/coverage.csv")
    assert (table["truths"] == "ensemble").all()
    assert {"regime", "bias_dominated_points", "bound_holds", "tightness_median"} <= set(table)
    # an ensemble's rows keep the coverage verdicts
    assert not table["verdict"].str.startswith("bound holds").any()


def test_a_truth_the_chain_stops_on_is_counted_not_judged(monkeypatch):
    from smpvisco.core.errors import InputError

    def stop(*args, **kwargs):
        raise InputError("realisation", "1 negative Prony moduli")

    no_data = lambda *args: (None, None)  # noqa: E731 (no data needed)
    monkeypatch.setattr(coverage_realisations, "_raw_data", no_data)
    monkeypatch.setattr(coverage_realisations, "identify", stop)
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    path = ROOT / "data/reference/virtual_nafion.yaml"
    ensemble = {"truths": "ensemble", "truth_perturbation": PERTURBATION}
    spec = coverage_realisations.realisation_truth(path, ensemble, 0)
    record = coverage_realisations.realisation(
        spec, config, 5, replicates=2, bootstrap_seed=1, truths="ensemble"
    )
    assert "negative Prony moduli" in record["failed"] and record["truth"]["processes"]
    # the shipped truth must identify: there the error stops the study
    with pytest.raises(InputError):
        coverage_realisations.realisation(path, config, 5, replicates=2, bootstrap_seed=1)
    judged = _bias_records(np.random.default_rng(16), K=9, bias=[0.0], widen=[0.0])
    rows = coverage_tables.coverage_table([*judged, record])
    assert {(row["K"], row["failed"]) for row in rows} == {(9, 1)}
    assert coverage_tables.coverage_metrics(rows)["failed"] == 1
    with pytest.raises(InputError, match="all 1 realisations"):
        coverage_tables.coverage_table([record])
