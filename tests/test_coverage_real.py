"""Leave-one-isotherm-out coverage on real data (smpvisco.analysis.uncertainty.coverage_real):
counts and intervals by hand, the z-scores against independent factors by hand, and one fold
on pyvisco's real sweeps checked against the card's own route."""

import math

import numpy as np
import pandas as pd
import pytest
import yaml

from smpvisco.analysis.checks.run_config import prepare_config
from smpvisco.analysis.uncertainty.coverage_real import (
    _local_sigma,
    coverage_summary,
    factor_zscores,
    hold_out,
)
from smpvisco.analysis.uncertainty.coverage_statistics import clopper_pearson
from smpvisco.identification import dma
from smpvisco.identification.chain import identify
from smpvisco.identification.steps.ingest import ingest as ingest_step


def _fold(z_storage, z_loss):
    return {"channels": {"storage_MPa": {"z": z_storage}, "loss_MPa": {"z": z_loss}}}


def test_coverage_counts_points_inside_the_normal_quantile():
    # z = 1.6 is inside the 90 % band (|z| <= 1.645), 1.7 outside; NaN is not counted
    folds = [_fold([0.0, 1.6, -1.7], [2.0, float("nan")]), _fold([1.0], [-1.0, 0.5])]
    result = coverage_summary(folds)["90"]
    assert result["storage_MPa"]["inside"] == 3 and result["storage_MPa"]["points"] == 4
    assert result["loss_MPa"]["inside"] == 2 and result["loss_MPa"]["points"] == 3
    assert result["all"]["inside"] == 5 and result["all"]["points"] == 7
    assert result["all"]["interval_points"] == list(clopper_pearson(5, 7))
    assert result["all"]["isotherms"] == 2
    assert not result["storage_MPa"]["in_acceptance"]  # 0.75 < 0.80


def test_local_sigma_is_the_rms_of_the_nearby_residuals():
    x = np.arange(20.0) * 0.1  # 0 .. 1.9 decades
    residual = np.where(x < 1.0, 0.1, 0.3)
    sigma = _local_sigma(x, residual, np.array([0.2, 1.7]))
    # within 0.5 decades of 0.2 only residuals 0.1; of 1.7 only 0.3
    np.testing.assert_allclose(sigma, [0.1, 0.3])


def test_factor_zscores_by_hand():
    ours = pd.DataFrame(
        {
            "temperature_C": [-10.0, 0.0, 10.0, 40.0],
            "log10_aT": [2.0, 0.0, -1.0, -3.0],
            "log10_aT_std": [0.5, 0.0, 0.25, 0.1],
        }
    )
    theirs = pd.DataFrame(
        {"temperature_C": [-11.0, 0.0, 10.5, 20.0], "log10_aT": [1.0, 0, -1.5, -2]}
    )
    z = factor_zscores(ours, theirs)
    # 40 degC has no partner within 2 degC, 0 degC is the reference (std 0)
    assert z["temperature_C"] == [-10.0, 10.0]
    assert z["z"] == [2.0, 2.0]
    assert z["rms_z"] == 2.0
    assert z["rms_difference"] == pytest.approx(math.sqrt((1.0 + 0.25) / 2))


@pytest.fixture(scope="module")
def eplexor():
    config = yaml.safe_load(open("tests/config.pyvisco_eplexor.yaml"))
    prepare_config(config, ".")
    dataset = config["dataset"]
    return config, ingest_step([dataset["path"]], dataset, config["ingest"]).frame


def test_a_fold_predicts_the_held_out_sweep_by_the_cards_own_route(eplexor):
    config, frame = eplexor
    label = sorted(frame["segment"].unique(), key=lambda s: int(s.rsplit("_", 1)[1]))[10]
    fold = hold_out(frame, label, config, "frequency")
    held = frame[frame["segment"] == label]
    rest = frame[frame["segment"] != label]
    series = identify(rest, config, dataset_format="frequency").series
    # the card's own route: E', E'' at the sweep's frequencies at T_k (eq. 11 with its shift)
    storage, loss, _ = dma.dynamic_moduli(
        series, held["omega_rad_s"].to_numpy(), held["temperature_C"].mean()
    )
    # same card, the same reduced frequency composed two ways: only rounding differs
    np.testing.assert_allclose(
        fold["channels"]["storage_MPa"]["predicted"], np.log10(storage), atol=1e-9
    )
    np.testing.assert_allclose(fold["channels"]["loss_MPa"]["predicted"], np.log10(loss), atol=1e-9)
    # the fold never saw the held-out sweep: its law differs from the full data's at T_k
    full = identify(frame, config, dataset_format="frequency").series
    T = held["temperature_C"].mean()
    assert fold["log10_aT"] != pytest.approx(float(full.shift.log10a(T)), abs=1e-6)
    assert fold["law_sigma"] >= 0 and np.all(np.asarray(fold["channels"]["loss_MPa"]["sigma"]) > 0)
