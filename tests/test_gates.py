"""The gates of tests/tolerances.yaml mean what they say: each changed band fails on a
deliberately wrong value, a NaN fails naming its cases, and a check that does not apply is
listed as not applicable with its reason (neither a pass nor a failure)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from smpvisco.analysis.checks.tolerances import (
    FAIL,
    NOT_APPLICABLE,
    PASS,
    evaluate,
    failed,
    format_table,
    load_checks,
    not_applicable_reasons,
)

REPO = Path(__file__).resolve().parents[1]
TOLERANCES = REPO / "tests/tolerances.yaml"
TRUTH = "results/evaluation/identification_vs_truth.json"


def _status(tmp_path, name, file, payload):
    (tmp_path / file).parent.mkdir(parents=True, exist_ok=True)
    (tmp_path / file).write_text(json.dumps(payload))
    check = next(c for c in load_checks(TOLERANCES) if c.name == name)
    row = evaluate([check], root=tmp_path).iloc[0]
    return row["status"], row["reason"]


@pytest.mark.parametrize(
    ("z_rms", "status"),
    [
        (1.113, PASS),  # the shipped data (default and CI configurations)
        (0.6, PASS),
        (1.9, PASS),
        (0.11, FAIL),  # sigma overestimated tenfold: passed the old 0..2 band
        (0.45, FAIL),  # overestimated a little more than twofold
        (2.1, FAIL),  # underestimated a little more than twofold
    ],
)
def test_uncertainty_calibration_is_a_factor_two_band_both_ways(tmp_path, z_rms, status):
    got, _ = _status(tmp_path, "shift_uncertainty_calibration", TRUTH, {"shift": {"z_rms": z_rms}})
    assert got == status


def test_shift_gate_is_on_the_offset_removed_error(tmp_path):
    """0.2 decades of real shifting error on top of eq. 10's 0.092 offset at T_ref: the old
    absolute gate (<= 0.3) passed it; the offset-removed gate fails it."""
    wrong = {"shift": {"max_abs_relative": 0.2, "max_abs_absolute": 0.292}}
    assert _status(tmp_path, "shift_max_relative_error_vs_truth", TRUTH, wrong)[0] == FAIL
    shipped = {"shift": {"max_abs_relative": 0.0099, "max_abs_absolute": 0.0941}}
    assert _status(tmp_path, "shift_max_relative_error_vs_truth", TRUTH, shipped)[0] == PASS
    names = [c.name for c in load_checks(TOLERANCES)]
    assert "shift_max_abs_error_vs_truth" not in names  # information in the report only


def test_targets_are_labelled_targets_with_their_reason_here():
    checks = {c.name: c for c in load_checks(TOLERANCES)}
    for name in ("membrane_mean_newton_iterations", "membrane_recovers_to_round_holes"):
        assert checks[name].kind == "target"
        # the reason stands in the repository: no pointer to notes elsewhere
        # (tests/test_docs.py refuses outside references in every tracked file)
        assert "issue" not in checks[name].source.lower()
        assert ".md" not in checks[name].source + checks[name].why


CHECKS = """
checks:
  - {name: a, file: m.json, key: x, kind: correctness, source: truth, target: 1.0,
     tolerance: 0.1, mode: abs, why: test}
  - {name: b, file: m.json, key: gap, kind: correctness, source: truth, target: 0.03,
     tolerance: 0, mode: max, why: test}
  - {name: c, file: m.json, key: renamed, kind: correctness, source: truth, target: 0,
     tolerance: 0, mode: max, why: test}
  - {name: d, file: other.json, key: x, kind: correctness, source: truth, target: 0,
     tolerance: 0, mode: max, why: test}
  - {name: e, file: m.json, key: x, kind: stability, source: baseline of default, target: 1,
     tolerance: 0.1, mode: abs, why: test, configurations: [default]}
  - {name: f, file: m.json, key: x, kind: correctness, source: truth, target: 1,
     tolerance: 0.1, mode: abs, why: test, stage: membrane}
"""


@pytest.fixture
def artifacts(tmp_path):
    (tmp_path / "t.yaml").write_text(CHECKS)
    (tmp_path / "m.json").write_text(
        json.dumps({"x": 1.05, "gap": float("nan"), "gap_non_finite_cases": ["tme_85"]})
    )
    return tmp_path


def test_statuses_and_reasons(artifacts):
    reasons = not_applicable_reasons(artifacts / "t.yaml", "virtual_wlf", ["strips"])
    frame = evaluate(load_checks(artifacts / "t.yaml"), artifacts, reasons)
    status = dict(zip(frame["metric"], frame["status"], strict=True))
    reason = dict(zip(frame["metric"], frame["reason"], strict=True))
    assert status == {
        "a": PASS,
        "b": FAIL,  # NaN worst case: fails, naming the case
        "c": NOT_APPLICABLE,  # key absent: listed with why, never a pass
        "d": NOT_APPLICABLE,  # artifact not produced in this run
        "e": NOT_APPLICABLE,  # configuration excluded
        "f": NOT_APPLICABLE,  # stage switched off
    }
    assert "tme_85" in reason["b"] and "not a finite number" in reason["b"]
    assert "m.json has no renamed" in reason["c"]
    assert "other.json was not produced" in reason["d"]
    assert "default only" in reason["e"] and "virtual_wlf" in reason["e"]
    assert "stage 'membrane' is switched off" in reason["f"]
    assert list(frame["pass"]) == [True, False, False, False, False, False]
    assert list(failed(frame)["metric"]) == ["b"]
    table = format_table(frame)
    assert table.splitlines()[-1] == "1 passed, 1 failed, 4 not applicable"
    assert "n/a  (stage 'membrane' is switched off" in table


def test_a_value_that_is_not_a_number_fails(artifacts):
    (artifacts / "m.json").write_text(json.dumps({"x": None, "gap": "broken"}))
    frame = evaluate(load_checks(artifacts / "t.yaml")[:2], artifacts)
    assert list(frame["status"]) == [FAIL, FAIL]


def test_the_shipped_configurations_leave_no_check_out():
    """On default and CI every check applies (the CI run also asserts none is n/a)."""
    for configuration in ("default", "ci"):
        assert not not_applicable_reasons(TOLERANCES, configuration, ["strips", "membrane"])


def _tan_delta_rows(tmp_path, truth_at_edge):
    sweep = {"versus_measured": {"tan_delta_peak_difference_C": 22.5}}
    (tmp_path / "results/dma_sweep").mkdir(parents=True, exist_ok=True)
    (tmp_path / "results/dma_sweep/metrics.json").write_text(json.dumps(sweep))
    if truth_at_edge is not None:
        truth = {"sweep_cell_averaged": {"truth_tan_delta_peak_at_sweep_edge": truth_at_edge}}
        (tmp_path / TRUTH).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / TRUTH).write_text(json.dumps(truth))
    reasons = not_applicable_reasons(TOLERANCES, "virtual_wlf", [], root=tmp_path)
    check = next(c for c in load_checks(TOLERANCES) if c.name == "tan_delta_peak_vs_measured_sweep")
    return evaluate([check], tmp_path, reasons).iloc[0]


def test_tan_delta_peak_check_is_not_applicable_only_without_a_true_peak(tmp_path):
    """A truth tan d without an interior peak: n/a with that reason; a truth with a peak, or
    real data (no truth file), and the same 22.5 degC gap fails."""
    row = _tan_delta_rows(tmp_path / "monotone", truth_at_edge=True)
    assert row["status"] == NOT_APPLICABLE and "no peak inside the sweep range" in row["reason"]
    assert _tan_delta_rows(tmp_path / "peaked", truth_at_edge=False)["status"] == FAIL
    assert _tan_delta_rows(tmp_path / "measured", truth_at_edge=None)["status"] == FAIL


def _eq5_spectrum_row(tmp_path, card_spectrum):
    (tmp_path / "results/prony").mkdir(parents=True, exist_ok=True)
    (tmp_path / "results/prony/metrics.json").write_text(
        json.dumps({"card_spectrum": card_spectrum})
    )
    truth = {"spectrum": {"ss_paper": {"max_abs_log10H": 0.207}}}
    (tmp_path / TRUTH).parent.mkdir(parents=True, exist_ok=True)
    (tmp_path / TRUTH).write_text(json.dumps(truth))
    reasons = not_applicable_reasons(TOLERANCES, "any", [], root=tmp_path)
    name = "spectrum_schwarzl_staverman_H_vs_truth"
    check = next(c for c in load_checks(TOLERANCES) if c.name == name)
    return evaluate([check], tmp_path, reasons).iloc[0]


def test_eq5_spectrum_gates_only_a_card_built_on_it(tmp_path):
    """The eq. 5 spectrum's error vs truth (0.207 decades, as measured on the virtual
    acrylate) fails where the staircase card takes its moduli from it, and is n/a (with
    the reason) where the card comes from the NNLS spectrum or from least squares."""
    assert _eq5_spectrum_row(tmp_path / "ss", "schwarzl_staverman")["status"] == FAIL
    for route in ("nnls", "none"):
        row = _eq5_spectrum_row(tmp_path / route, route)
        assert row["status"] == NOT_APPLICABLE and "eq. 5 spectrum" in row["reason"]
