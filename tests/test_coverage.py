"""Tests of smpvisco.analysis.coverage: the judging of bands against truth, on hand-built
bands with known answers, and one small realisation end to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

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
