"""Tests of the report's uncertainty section: the paper-inside-the-band verdict and rows."""

from __future__ import annotations

from smpvisco.reporting import uncertainty_section as us

ENTRY = {"median": 1.0, "lo_95": 0.9, "hi_95": 1.1, "total_lo_95": 0.8, "total_hi_95": 1.2}


def test_paper_value_inside_and_outside_the_band():
    assert us.paper_in_band(1.15, ENTRY) == us.INSIDE  # inside the total band only
    assert us.paper_in_band(1.15, ENTRY, prefix="").startswith(us.OUTSIDE)
    verdict = us.paper_in_band(0.5, ENTRY)
    assert verdict.startswith(us.OUTSIDE) and "0.3" in verdict  # 0.8 - 0.5
    assert us.paper_in_band(None, ENTRY) == ""
    assert us.paper_in_band(1.0, {"median": 1.0, "lo_95": float("nan"), "hi_95": 1.0}) == (
        "not computed"
    )


def test_scalar_rows_judge_the_configured_paper_values():
    metrics = {
        "G_eq": {**ENTRY, "lo_90": 0.95, "hi_90": 1.05},
        "transition_onset_C": {"median": 55.0, "lo_95": 54.0, "hi_95": 56.0},
    }
    rows = {
        r["quantity"]: r
        for r in us.scalar_rows(metrics, {"G_eq": 1.0, "transition_span_C": [50.0, 140.0]})
    }
    assert rows["G_eq [MPa]"]["verdict"] == us.INSIDE
    assert rows["transition onset [degC]"]["verdict"].startswith(us.OUTSIDE)
    assert rows["G_eq [MPa]"]["90 % (noise)"] == "0.95 .. 1.05"
    # without a paper section nothing is judged
    assert all(r["verdict"] == "" for r in us.scalar_rows(metrics, None))


def test_strip_rows_judge_separation_and_merge():
    metrics = {
        "n_replicates": 4,
        "separation_C": {
            "median": 40.0,
            "lo_90": 40.0,
            "hi_90": 40.0,
            "lo_95": 40.0,
            "hi_95": 40.0,
        },
        "tme_85_T_recovery_10_C": {"median": 56.0, "lo_90": 55.5, "hi_90": 56.5},
    }
    rows = {r["quantity"]: r for r in us.strip_rows(metrics, {"dual_separation_C": 80.0})}
    assert rows["separation_C"]["verdict"].startswith(us.OUTSIDE)
    assert rows["tme_85_T_recovery_10_C"]["verdict"] == ""
    assert "n_replicates" not in rows
