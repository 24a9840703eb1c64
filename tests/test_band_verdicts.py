"""The "paper value inside the 95 % band" verdict on hand-made bands
(analysis.claims.band_verdicts)."""

from __future__ import annotations

import math

import pytest

from smpvisco.analysis.claims import band_verdicts as bv

# a noise band and, around it, a total band (noise + the card's error)
ENTRY = {
    "median": 1.0,
    "lo_90": 0.95,
    "hi_90": 1.05,
    "lo_95": 0.9,
    "hi_95": 1.1,
    "total_lo_90": 0.85,
    "total_hi_90": 1.15,
    "total_lo_95": 0.8,
    "total_hi_95": 1.2,
}
NOISE_ONLY = {k: v for k, v in ENTRY.items() if not k.startswith("total_")}
PAPER = {
    "G_eq": 0.087,
    "kappa": 744.4,
    "transition_span_C": [50.0, 140.0],
    "tme_programming_C": [85.0, 120.0, 155.0],
    "dual_separation_C": 80.0,
    "dual_merge_C": 130.0,
}


def test_a_value_inside_the_total_band_is_inside_at_distance_zero():
    judged = bv.check(1, "G_eq [MPa]", 1.15, ENTRY)
    assert judged.inside is True and judged.distance == 0.0 and judged.band == "total"
    assert judged.intervals == {90: (0.85, 1.15), 95: (0.8, 1.2)}
    # the band's ends belong to it
    assert bv.check(1, "q", 1.2, ENTRY).inside is True


def test_a_value_outside_is_judged_with_its_distance_to_the_nearer_end():
    above = bv.check(1, "q", 1.5, ENTRY)
    assert above.inside is False and above.direction == "above"
    assert above.distance == pytest.approx(0.3)  # 1.5 - 1.2, exact but for rounding
    below = bv.check(1, "q", 0.5, ENTRY)
    assert below.direction == "below" and below.distance == pytest.approx(0.3)  # 0.8 - 0.5


def test_without_a_total_band_the_noise_band_is_judged():
    judged = bv.check(1, "q", 1.15, NOISE_ONLY)
    assert judged.band == "noise" and judged.inside is False
    assert judged.distance == pytest.approx(0.05)  # 1.15 - 1.1


def test_a_missing_band_or_paper_value_is_not_judged():
    for entry in (None, {}, {"median": 1.0, "lo_95": math.nan, "hi_95": 1.0}):
        judged = bv.check(2, "q", 1.0, entry)
        assert judged.inside is None and judged.band == "" and not judged.intervals
    no_paper = bv.check(4, "q", None, ENTRY)
    assert no_paper.inside is None and no_paper.intervals  # the interval is still shown


def test_a_claim_is_inside_only_when_every_judged_value_is():
    inside, outside = bv.check(1, "a", 1.0, ENTRY), bv.check(1, "b", 2.0, ENTRY)
    unjudged = bv.check(1, "c", None, ENTRY)
    assert bv.claim_verdict([inside, unjudged]) is True
    assert bv.claim_verdict([inside, outside]) is False
    assert bv.claim_verdict([unjudged]) is None


def _band(lo, hi):
    return {"median": 0.5 * (lo + hi), "lo_90": lo, "hi_90": hi, "lo_95": lo, "hi_95": hi}


def test_claim_checks_map_each_claim_to_its_bands():
    uncertainty = {
        "G_eq": {**ENTRY, "median": 0.087, "total_lo_95": 0.086, "total_hi_95": 0.088},
        "kappa": _band(700.0, 720.0),  # the paper's 744.4 lies 24.4 above
        "transition_onset_C": _band(45.0, 55.0),
        "transition_end_C": _band(120.0, 125.0),
    }
    strips = {
        "tme_120_T_recovery_10_C": _band(78.0, 79.0),
        "tme_85_T_recovery_10_C": _band(55.0, 56.0),
        "separation_C": _band(75.0, 85.0),
        "merge_C": _band(150.0, 160.0),
    }
    claim_4 = {"cases": ["tme_85", "tme_120"], "programming_C": [85.0, 120.0], "level": 0.1}
    claims = {"model": {"claim_4": claim_4}}
    checks = bv.claim_band_checks(uncertainty, strips, claims, PAPER, band_measure="strain")
    by = {(c.label, c.quantity): c for c in checks}
    assert by["1", "G_eq [MPa]"].inside is True
    kappa = by["1", "kappa [MPa]"]
    assert kappa.inside is False and kappa.distance == pytest.approx(24.4)
    assert by["3", "transition end [degC]"].distance == pytest.approx(15.0)  # 140 - 125
    # claim 4: the paper's 80 degC is judged at the middle Td (120) only
    at_120 = by["4", "T at 10 % recovery, Td = 120 degC [degC]"]
    assert at_120.paper == 80.0 and at_120.distance == pytest.approx(1.0)
    assert by["4", "T at 10 % recovery, Td = 85 degC [degC]"].inside is None
    # claim 7: the strip bands belong to the configured reading only
    assert by["7 (strain)", "separation [degC]"].inside is True
    assert by["7 (strain)", "merge [degC]"].distance == pytest.approx(20.0)
    assert by["7 (recovered_strain)", "merge [degC]"].band == ""
    # claims without a band are listed, not left out
    assert {c.claim for c in checks if not c.band} >= {2, 5, 6, 8}
    assert bv.claim_verdict([c for c in checks if c.claim == 1]) is False


def test_absent_paper_values_and_no_strips_are_not_judged():
    checks = bv.claim_band_checks({"G_eq": ENTRY}, {}, {}, {"G_eq": None})
    assert all(c.inside is None for c in checks)
    assert next(c for c in checks if c.quantity.startswith("G_eq")).intervals
    assert all(c.inside is None for c in bv.claim_band_checks({"G_eq": ENTRY}, {}, {}, None))


def test_metrics_carry_every_claim_quantity_with_its_interval():
    checks = bv.claim_band_checks({"kappa": _band(700.0, 720.0)}, {}, {}, PAPER)
    metrics = bv.band_check_metrics(checks)
    kappa = metrics["claim_1_2"]
    assert kappa["quantity"] == "kappa [MPa]" and kappa["lo_95"] == 700.0
    assert kappa["inside"] is False and kappa["distance"] == pytest.approx(24.4)
    assert "claim_7_strain_1" in metrics
    assert not any("." in key for key in metrics)
