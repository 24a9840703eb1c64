"""Tests of smpvisco.analysis.coverage: the judging of bands against truth, on hand-built
bands with known answers, and one small realisation end to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from smpvisco.analysis import bootstrap as bs
from smpvisco.analysis import coverage as cv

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
    covered = cv.judge(bands, {"q": [0.5, 0.0, 0.5]}, levels=(0.9,))["q"]
    assert covered["noise_90"] == [True, None, False]
    assert covered["total_90"] == [True, None, True]


def test_coverage_table_is_the_fraction_over_realisations():
    realisations = [
        {"replicates": 5, "covered": {"q": {"noise_90": [True, None, False]}}},
        {"replicates": 5, "covered": {"q": {"noise_90": [False, None, False]}}},
        {"replicates": 5, "covered": {"q": {"noise_90": [True, None, True]}}},
    ]
    (row,) = cv.coverage_table(realisations)
    assert row["K"] == 3 and row["R"] == 5 and row["points"] == 2
    assert row["coverage_mean"] == pytest.approx((2 / 3 + 1 / 3) / 2)
    assert row["coverage_min"] == pytest.approx(1 / 3)
    assert row["coverage_max"] == pytest.approx(2 / 3)
    metrics = cv.coverage_metrics([row])
    assert metrics["q_noise_90_mean"] == pytest.approx(0.5)


def test_clopper_pearson_matches_its_closed_forms_and_the_binomial_tails():
    from scipy.stats import binom

    # k = n and k = 0 have closed forms: lo = (alpha/2)^(1/n), hi = 1 - (alpha/2)^(1/n)
    assert cv.clopper_pearson(20, 20) == pytest.approx((0.025 ** (1 / 20), 1.0))
    assert cv.clopper_pearson(0, 50) == pytest.approx((0.0, 1 - 0.025 ** (1 / 50)))
    # inside, each limit is the p at which the binomial tail beyond k is alpha/2
    lo, hi = cv.clopper_pearson(16, 20)
    assert binom.sf(15, 20, lo) == pytest.approx(0.025, rel=1e-9)
    assert binom.cdf(16, 20, hi) == pytest.approx(0.025, rel=1e-9)


def test_verdicts_of_a_calibrated_90_band_at_K_20():
    # 20/20 (probability 0.9^20 = 0.12 for a calibrated band): outside the range but the
    # exact interval (0.83, 1) contains 0.90
    row = cv.coverage_row(np.ones((20, 1)), 90)
    assert row["covered"] == 20 and row["interval_method"] == "Clopper-Pearson"
    assert row["verdict"].startswith("consistent with 0.90") and "outside 80-97 %" in row["verdict"]
    assert cv.coverage_row(np.r_[np.ones(16), np.zeros(4)][:, None], 90)["verdict"] == (
        "inside 80-97 %"
    )
    # 12/20: interval (0.36, 0.81) excludes 0.90
    assert cv.coverage_row(np.r_[np.ones(12), np.zeros(8)][:, None], 90)["verdict"] == (
        "inconsistent"
    )
    # a 95 % band has no range: only the interval is judged
    assert cv.coverage_row(np.ones((20, 1)), 95)["verdict"].startswith("consistent with 0.95")


def test_curve_interval_resamples_realisations_not_points():
    rng = np.random.default_rng(3)
    # 40 realisations x 30 points, every point of a realisation judged alike (fully
    # correlated): the interval must be as wide as for 40 binomial trials, not 1200
    per_realisation = rng.random(40) < 0.9
    hits = np.repeat(per_realisation[:, None].astype(float), 30, axis=1)
    row = cv.coverage_row(hits, 90)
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
        lo, hi = np.quantile(draws, [0.05, 0.95], axis=0, method=bs.QUANTILE_METHOD)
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
    calibrated = cv.dispersion_table(
        _fake_realisations(rng, K=400, error_sd=0.01, bootstrap_sd=0.01)
    )
    under = cv.dispersion_table(_fake_realisations(rng, K=400, error_sd=0.02, bootstrap_sd=0.01))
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
    result = cv.realisation(
        ROOT / "data/reference/virtual_nafion.yaml", config, 123, replicates=3, bootstrap_seed=1
    )
    assert set(result["covered"]) == {"log10_aT", "log10_E", "storage_MPa", "tan_delta"}
    # the reference segment's shift factor is 0 in every replicate: left out
    assert result["covered"]["log10_aT"]["noise_90"].count(None) == 1
    # the truth of a new realisation differs from the shipped data's identification by
    # the identification error, which is of the order of the shipped one (0.1 decade)
    assert np.max(np.abs(result["point_error"]["log10_aT"])) < 0.1


def test_calibrated_percentile_coverage_matches_the_order_statistics():
    # n = 19, 90 %: the quantiles at p (n + 1) fall on order statistics 1 and 19, and a new
    # draw lies between the j-th and (n+1-j)-th of n with probability (n + 1 - 2j) / (n + 1),
    # whatever the distribution: exactly 0.90; 0.004 is 4 Monte Carlo standard errors
    assert cv.calibrated_percentile_coverage(19, 0.9) == pytest.approx(18 / 20, abs=0.004)
    # n = 39, 95 %: order statistics 1 and 39, exactly 0.95
    assert cv.calibrated_percentile_coverage(39, 0.95) == pytest.approx(38 / 40, abs=0.004)
    # n = 199, 90 %: order statistics 10 and 190
    assert cv.calibrated_percentile_coverage(199, 0.9, draws=20_000) == pytest.approx(
        181 / 200,
        abs=0.009,  # 4 standard errors of 20,000 draws
    )
    # n = 10, 90 %: the positions 0.55 and 10.45 lie outside the draws, the band stops at
    # the extremes (order statistics 1 and 10): 9 / 11, the most 10 draws can give
    assert cv.calibrated_percentile_coverage(10, 0.9) == pytest.approx(9 / 11, abs=0.004)


def test_dispersion_pools_realisations_whose_noise_differs():
    # half the realisations have three times the noise of the others (the local
    # sensitivity of the chain differs from one data set to the next): the estimate's
    # spread is the RMS of the two, sqrt(5) = 2.24 times the smaller, which a median of
    # the within-realisation spreads would not see (ratio 1.58 instead of 1)
    rng = np.random.default_rng(5)
    quiet = _fake_realisations(rng, K=400, error_sd=0.01, bootstrap_sd=0.01)
    loud = _fake_realisations(rng, K=400, error_sd=0.03, bootstrap_sd=0.03)
    for row in cv.dispersion_table(quiet + loud):
        assert row["ratio_median"] == pytest.approx(1.0, abs=0.07), row


def test_each_realisation_draws_its_own_replicates():
    # a shared bootstrap seed gives every realisation the same R draws: their bands share
    # one sampling error and the K judgements are not independent
    section = {"seed": 1000, "bootstrap_seed": 7}
    seeds = [cv.realisation_seeds(section, k) for k in range(50)]
    assert seeds[3] == (1003, 10)
    assert len({noise for noise, _ in seeds}) == len({boot for _, boot in seeds}) == 50


@pytest.mark.slow
def test_coverage_of_a_least_squares_card_on_the_data_span(tmp_path):
    # the virtual acrylate: least-squares card, dma range null (the data's span), no strips
    import json
    import subprocess
    import sys

    import pandas as pd

    workdir = tmp_path / "run"
    workdir.mkdir()
    for name in ("Snakefile", "config.yaml", "profiles", "workflow", "scripts", "data", "tests"):
        (workdir / name).symlink_to(ROOT / name)
    small = workdir / "small.yaml"
    small.write_text(
        json.dumps({"uncertainty": {"coverage": {"realisations": 2, "replicates": 4}}})
    )
    snakemake = str(Path(sys.executable).with_name("snakemake"))
    configs = ["tests/config.virtual_acrylate.yaml", str(small)]
    run = subprocess.run(
        [snakemake, "-j2", "coverage", "--configfile", *configs],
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
