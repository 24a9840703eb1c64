"""The calibration of a virtual Nafion to the paper's DMA numbers (smpvisco.synthetic.calibration,
dma_numbers, calibration_screen).

It may read the DMA side of the config only: claims 4-8 (strip and membrane protocols and
their paper values) must be predictions of the calibrated truth, never inputs of it.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from smpvisco.analysis.claims import verdicts as claims
from smpvisco.synthetic import calibration, calibration_screen, dma_numbers, truth_file

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "config.yaml").read_text())
OLD_TRUTH = ROOT / "data/reference/virtual_nafion.yaml"
NEW_TRUTH = ROOT / "data/reference/virtual_nafion_paper_dma.yaml"
RECORD = ROOT / "data/reference/virtual_nafion_paper_dma.calibration.json"

# What claims 4-8 are made of: the strip and membrane protocols, their metrics and stages,
# and the paper's values of those claims.
FORBIDDEN_SECTIONS = ("protocols", "recovery", "membrane", "stages", "uncertainty")
FORBIDDEN_PAPER = ("tme_programming_C", "dual_separation_C", "dual_merge_C", "membrane_sequence_C")


class Poisoned(dict):
    """A config mapping that fails on any read of a claim 4-8 input, however it is read."""

    def __init__(self, data, forbidden):
        super().__init__(data)
        self.forbidden = set(forbidden)

    def _check(self, key):
        if key in self.forbidden:
            raise AssertionError(f"calibration read {key!r}, an input of claims 4-8")

    def __getitem__(self, key):
        self._check(key)
        return super().__getitem__(key)

    def get(self, key, default=None):
        self._check(key)
        return super().get(key, default)

    def items(self):
        raise AssertionError("calibration iterated over the whole config")

    values = keys = __iter__ = items  # noqa: PLE0704 - every bulk read is forbidden


def poisoned_config() -> dict:
    config = copy.deepcopy(CONFIG)
    config["paper"] = Poisoned(config["paper"], FORBIDDEN_PAPER)
    return Poisoned(config, FORBIDDEN_SECTIONS)


def stripped_config() -> dict:
    config = {k: v for k, v in copy.deepcopy(CONFIG).items() if k not in FORBIDDEN_SECTIONS}
    config["paper"] = {k: v for k, v in config["paper"].items() if k not in FORBIDDEN_PAPER}
    return config


def test_dma_inputs_hold_no_claim_4_to_8_input():
    inputs = dma_numbers.dma_inputs(poisoned_config())
    assert not set(FORBIDDEN_SECTIONS) & set(inputs)
    assert not set(FORBIDDEN_PAPER) & set(inputs["paper"])
    # the poisoning bites: reading a forbidden key does fail
    with pytest.raises(AssertionError, match="claims 4-8"):
        poisoned_config()["protocols"]
    with pytest.raises(AssertionError, match="claims 4-8"):
        poisoned_config()["paper"].get("dual_merge_C")


def test_calibration_reads_none_of_claims_4_to_8():
    """A screened least-squares iteration on a poisoned config (any read of a strip or
    membrane input raises) runs, and its numbers are those measured with a config from
    which those sections are removed, and with the full config."""
    start = truth_file.load_truth(OLD_TRUTH)
    kwargs = {"max_iterations": 1, "screen_draws": 5, "screen_keep": 1}
    result = calibration.calibrate(start, poisoned_config(), **kwargs)
    for config in (stripped_config(), CONFIG):
        assert dma_numbers.measure(result.spec, config) == result.measured


def test_residual_bands_are_the_claims_reproduced_bands():
    """RESIDUAL_SCALES must be where smpvisco.analysis.claims.verdicts switches from "reproduced" to
    "partly": just inside a band is reproduced, just outside is not."""
    paper = CONFIG["paper"]
    s = dma_numbers.RESIDUAL_SCALES
    for key in ("G_eq", "kappa"):
        for factor, verdict in ((0.99, claims.REPRODUCED), (1.01, claims.PARTLY)):
            prony = {"G_eq": paper["G_eq"], "kappa": paper["kappa"]}
            prony[key] = paper[key] * (1.0 + factor * s[key])
            assert claims.claim1_moduli(prony, paper).verdict == verdict
    lo, hi = paper["transition_span_C"]
    for key, index in (("onset_C", 0), ("end_C", 1)):
        for factor, verdict in ((0.99, claims.REPRODUCED), (1.01, claims.PARTLY)):
            span = [lo, hi]
            span[index] += factor * s[key]
            dma = {"transition": {"onset_C": span[0], "end_C": span[1], "end_rule": "crossing"}}
            assert claims.claim3_transition_span(dma, paper).verdict == verdict
    # claim 2: three conditions; one of them just outside its band makes it "partly"
    card = {"G_instantaneous": 245.0, "G_eq": 0.087, "E_neq": 669.96, "tau_max": 1e5}
    card["tau_min"] = 1e-20
    for key, metric, target in (
        ("G_span_decades", "log10_G_range_decades", dma_numbers.PAPER_G_SPAN_DECADES),
        ("tau_span_decades", "log10_tau_span_98_decades", dma_numbers.PAPER_TAU_SPAN_DECADES),
    ):
        for factor, verdict in ((0.99, claims.REPRODUCED), (1.01, claims.PARTLY)):
            prony = {
                **card,
                "log10_G_range_decades": dma_numbers.PAPER_G_SPAN_DECADES,
                "log10_tau_span_98_decades": dma_numbers.PAPER_TAU_SPAN_DECADES,
            }
            prony[metric] = target + factor * s[key]
            assert claims.claim2_spectrum_span(prony, paper).verdict == verdict


def test_coordinates_round_trip():
    spec = truth_file.load_truth(OLD_TRUTH)
    back = dma_numbers.from_coordinates(dma_numbers.to_coordinates(spec), spec)
    assert back.E_inf == pytest.approx(spec.E_inf, rel=1e-14)
    assert back.E_neq_total == pytest.approx(spec.E_neq_total, rel=1e-14)
    for a, b in zip(back.processes, spec.processes, strict=True):
        assert a.center_log10_tau == pytest.approx(b.center_log10_tau, abs=1e-14)
        assert a.width_decades == pytest.approx(b.width_decades, rel=1e-14)
        assert a.weight == pytest.approx(b.weight, rel=1e-14)


def test_scaled_moduli_hit_the_truth_level_targets():
    """E_inf, E_neq_total from the two linear equations: the truth's own G_eq and kappa by
    the paper's rules are then the targets (to rounding, 1e-12)."""
    cfg = dma_numbers.dma_inputs(CONFIG)
    targets = dma_numbers.Targets.from_paper(cfg["paper"])
    spec = calibration_screen.scaled_moduli(truth_file.load_truth(OLD_TRUTH), targets, cfg)
    got = calibration_screen.truth_numbers(spec, cfg)
    assert got["G_eq"] == pytest.approx(targets.G_eq, rel=1e-12)
    assert got["kappa"] == pytest.approx(targets.kappa, rel=1e-12)


def test_measure_uses_the_reports_transition_rule():
    """The transition the calibration measures is the one the workflow's DMA step writes:
    the same function on the same cell-averaged sweep (end rule included)."""
    from smpvisco.identification import dma

    spec = truth_file.load_truth(OLD_TRUTH)
    got = dma_numbers.measure(spec, CONFIG)
    assert got["end_rule"] in ("crossing", "valley")
    # the shipped truth's noise-free measurement: its transition is the default run's
    # (54.7 / 126.6 degC on the noisy data, issue 23) within the noise's few tenths
    assert 50.0 < got["onset_C"] < 60.0 and 120.0 < got["end_C"] < 132.0
    assert dma_numbers.dma is dma and dma.transition_metrics.__module__ == dma.__name__


@pytest.mark.skipif(not RECORD.exists(), reason="no calibrated truth committed yet")
def test_committed_truth_measures_as_recorded():
    """The committed truth file, measured again, gives the residuals its record states
    (rtol 1e-6: the same chain on the same numbers; only BLAS summation order may differ)."""
    record = json.loads(RECORD.read_text())
    got = dma_numbers.measure(truth_file.load_truth(NEW_TRUTH), CONFIG)
    for key, row in record["numbers"].items():
        assert got[key] == pytest.approx(row["measured"], rel=1e-6), key
    targets = dma_numbers.Targets.from_paper(CONFIG["paper"])
    res = dma_numbers.residuals(got, targets)
    assert float(res @ res) == pytest.approx(record["sum_of_squares"], rel=1e-5)
    assert all(math.isfinite(v) for v in res)
    # the calibration did better than the shipped truth on the DMA numbers
    assert record["sum_of_squares"] < record["start_sum_of_squares"]
    np.testing.assert_allclose(
        truth_file.load_truth(NEW_TRUTH).shift.coefficients, CONFIG["paper"]["shift_polynomial"]
    )


def test_kappa_constraint_is_the_tolerance_check():
    """The constraint guards tests/tolerances.yaml's kappa_vs_truth; its safe band lies
    inside that check's tolerance, and the residual is zero exactly inside the safe band."""
    checks = yaml.safe_load((ROOT / "tests/tolerances.yaml").read_text())["checks"]
    check = next(c for c in checks if c["name"] == "kappa_vs_truth")
    assert check["tolerance"] == dma_numbers.KAPPA_TRUTH_CHECK
    assert dma_numbers.KAPPA_TRUTH_SAFE < dma_numbers.KAPPA_TRUTH_CHECK
    safe, scale = dma_numbers.KAPPA_TRUTH_SAFE, dma_numbers.KAPPA_TRUTH_SCALE
    assert dma_numbers.kappa_constraint(-0.99 * safe) == 0.0
    assert dma_numbers.kappa_constraint(-(safe + scale)) == pytest.approx(1.0)
    assert dma_numbers.kappa_constraint(safe + 2 * scale) == pytest.approx(2.0)
