"""The chain's misfit in the bootstrap (smpvisco.analysis.uncertainty.misfit_draws): the walk's
variances by construction, an offset moves the factor by itself, and on pyvisco's real sweeps
(chain chi2_red ~ 84) a replicate is the point-noise replicate with the walk's offsets."""

import numpy as np
import pandas as pd
import pytest
import yaml

from smpvisco.analysis.checks.run_config import prepare_config
from smpvisco.analysis.uncertainty.misfit_draws import misfit_walk, offset_isotherms
from smpvisco.analysis.uncertainty.replicate_noise import ReplicateModel
from smpvisco.identification.steps.ingest import ingest as ingest_step
from smpvisco.identification.steps.shift import shift as shift_step

FACTORS = pd.DataFrame(
    {
        "segment": ["a", "b", "c", "d", "e"],
        "temperature_C": [0.0, 10.0, 20.0, 30.0, 40.0],
        "log10_aT_std": [0.4, 0.3, 0.0, 0.2, 0.5],
    }
)


def test_no_walk_within_the_noise_model():
    assert misfit_walk(FACTORS, 0.8) is None
    assert misfit_walk(FACTORS, 1.0) is None
    assert misfit_walk(FACTORS, None) is None


def test_walk_variance_is_the_part_the_chi2_adds():
    walk = misfit_walk(FACTORS, 4.0)  # 1 - 1/chi2 = 3/4
    target = FACTORS["log10_aT_std"].to_numpy() ** 2 * 0.75
    assert walk.reference == 2
    # the variance of a random walk is the sum of its increments' variances from the start
    inc = walk.increment_std**2
    np.testing.assert_allclose([inc[1] + inc[0], inc[1], 0, inc[3], inc[3] + inc[4]], target)
    draws = np.array([list(walk.offsets(np.random.default_rng(s)).values()) for s in range(4000)])
    assert np.all(draws[:, 2] == 0)
    # sample variances of 4000 normal draws: relative standard error sqrt(2/4000) = 2.2 %
    np.testing.assert_allclose(draws.var(axis=0)[[0, 1, 3, 4]], target[[0, 1, 3, 4]], rtol=0.1)


@pytest.fixture(scope="module")
def eplexor():
    config = yaml.safe_load(open("tests/config.pyvisco_eplexor.yaml"))
    prepare_config(config, ".")
    dataset = config["dataset"]
    ingested = ingest_step([dataset["path"]], dataset, config["ingest"])
    return config, ingested.frame, ingested.report


def test_an_offset_moves_the_isotherms_factor_by_itself(eplexor):
    config, frame, _ = eplexor
    base = shift_step(frame, "frequency", config["mastercurve"]).factors
    label = base["segment"].iloc[12]
    moved = shift_step(
        offset_isotherms(frame, {label: 0.3}), "frequency", config["mastercurve"]
    ).factors
    change = (moved["log10_aT"] - base["log10_aT"]).to_numpy()
    # the sweep's shape is unchanged, only its place on the axis: the pair fits on either
    # side find the same overlap moved by 0.3 (Newton's tolerance 1e-13 decades)
    np.testing.assert_allclose(change[12], 0.3, atol=1e-6)
    np.testing.assert_allclose(np.delete(change, 12), 0.0, atol=1e-6)


def test_a_walked_replicate_is_the_noise_replicate_with_the_walks_offsets(eplexor):
    config, frame, report = eplexor
    model = ReplicateModel.of(frame, report, "frequency")
    walked = model.with_misfit(config)
    # pyvisco's sweeps: chain chi2_red ~ 84, a Birge factor ~ 9
    assert walked.misfit is not None and walked.misfit.birge_factor > 5
    sample, _ = walked.draw(np.random.default_rng([3, 1]))
    # the same stream: the point noise first, then the walk's normal draws
    rng = np.random.default_rng([3, 1])
    noise_only, _ = model.draw(rng)
    offsets = walked.misfit.offsets(rng)
    pd.testing.assert_frame_equal(sample, offset_isotherms(noise_only, offsets))
    moved = np.log10(noise_only["omega_rad_s"] / sample["omega_rad_s"]).to_numpy()
    expected = noise_only["segment"].astype(str).map(offsets).to_numpy(dtype=float)
    np.testing.assert_allclose(moved, expected, atol=1e-12)
    assert np.ptp(expected) > 0.1  # offsets of the size of the reported std (0.2-0.4)
