import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
import yaml  # noqa: E402
from snakemake.utils import validate  # noqa: E402

from smpvisco.analysis.claims import verdicts as claims  # noqa: E402
from smpvisco.reporting.choices_section import modelling_choices  # noqa: E402
from smpvisco.reporting.report import build_report  # noqa: E402
from smpvisco.reporting.report_inputs import ReportInputs  # noqa: E402

PAPER = {
    "G_eq": 0.087,
    "kappa": 744.4,
    "transition_span_C": [50.0, 140.0],
    "tme_programming_C": [85.0, 120.0, 155.0],
    "dual_separation_C": 80.0,
    "dual_merge_C": 130.0,
    "membrane_sequence_C": [70.0, 85.0, 125.0, 170.0],
    "shift_polynomial": [2.76e-6, -4.78e-4, -0.171, 28.2],
}


@pytest.mark.parametrize(
    ("G_eq", "kappa", "verdict"),
    [
        (0.087, 744.4, claims.REPRODUCED),
        (0.0905, 730.0, claims.REPRODUCED),  # +4.0 %, -1.9 %
        (0.095, 744.4, claims.PARTLY),  # +9.2 %
        (0.2, 744.4, claims.NOT),
    ],
)
def test_claim1_bands(G_eq, kappa, verdict):
    assert claims.claim1_moduli({"G_eq": G_eq, "kappa": kappa}, PAPER).verdict == verdict


def test_missing_metrics_are_not_computed_rather_than_failed():
    assert claims.claim1_moduli({}, PAPER).verdict == claims.MISSING
    assert claims.claim8_membrane({}, PAPER).verdict == claims.MISSING
    assert all(v.verdict == claims.MISSING for v in claims.recovery_claims({}, PAPER))


def test_claim3_uses_the_worse_end():
    dma = {"transition": {"onset_C": 52.0, "end_C": 127.0, "end_rule": "valley"}}
    verdict = claims.claim3_transition_span(dma, PAPER)
    assert verdict.verdict == claims.PARTLY and "-13.0" in verdict.gap


def test_claim7_separation_and_merge():
    block = {
        "separation_C": 84.0,
        "merge_C": 151.0,
        "separation_pair_coincides_at_first": True,
        "merge_pair_differs_then_merges": True,
    }
    model = {"claim_7": {"strain": block}}
    assert claims.claim7_dual(model, "strain", PAPER).verdict == claims.PARTLY
    block["merge_C"] = 133.0
    assert claims.claim7_dual(model, "strain", PAPER).verdict == claims.REPRODUCED
    block["separation_pair_coincides_at_first"] = False
    assert claims.claim7_dual(model, "strain", PAPER).verdict == claims.PARTLY


def test_claim8_order_matters():
    seq = {"onset_C": 72, "most_open_C": 88, "most_closed_C": 120, "complete_C": 168}
    assert claims.claim8_membrane({"recovery": seq}, PAPER).verdict == claims.REPRODUCED
    seq["onset_C"] = 49
    assert claims.claim8_membrane({"recovery": seq}, PAPER).verdict == claims.PARTLY
    seq["most_open_C"] = 130
    assert claims.claim8_membrane({"recovery": seq}, PAPER).verdict == claims.NOT


def test_report_is_self_contained(tmp_path):
    config = yaml.safe_load(open("config.yaml"))
    validate(config, schema="workflow/schemas/config.schema.yaml")  # the workflow's defaults
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    png = tmp_path / "fig1.png"
    fig.savefig(png)
    plt.close(fig)
    inputs = ReportInputs(
        config=config,
        figures={1: png},
        metrics={"prony": {"G_eq": 0.0876, "kappa": 735.0}},
        choices=modelling_choices(config),
    )
    text = build_report(inputs)
    assert text.count("data:image/png;base64,") == 1
    # Opens offline: no reference to anything outside the file.
    assert not re.search(r"""(src|href)\s*=\s*["'](?!data:|#)""", text)
    assert "reproduced" in text and "not computed" in text
    assert "E_eq and E_glassy" in text


# --- every claim with a value that must fail ---------------------------------------------
# The shipped default run's numbers (metrics of results/prony, dma_sweep, recovery_claims,
# membrane), rounded; each test then breaks one of them.
PRONY = {
    "G_eq": 0.08757,
    "kappa": 734.9,
    "E_neq": 661.42,
    "G_instantaneous": 245.057,
    "log10_G_range_decades": 2.784,
    "tau_max": 1.934e5,
    "tau_min": 5.78e-20,
    "log10_tau_span_98_decades": 24.0,  # the shipped card: 19.89 (see below)
}


def test_claim1_fails_on_a_wrong_kappa():
    assert claims.claim1_moduli(PRONY, PAPER).verdict == claims.REPRODUCED
    assert claims.claim1_moduli({**PRONY, "kappa": 400.0}, PAPER).verdict == claims.NOT


def test_claim2_judges_the_tau_span_of_the_model():
    # The shipped card's G_i carry 98 % of their sum over 19.9 decades of tau, not the
    # 24.5 decades between its end terms (t = 2 tau at the ends of the master curve).
    shipped = claims.claim2_spectrum_span({**PRONY, "log10_tau_span_98_decades": 19.89}, PAPER)
    assert shipped.verdict == claims.PARTLY and "-4.1 decades (tau)" in shipped.gap, shipped
    assert "tau_1..tau_N: 24.5" in shipped.measured


def test_claim2_judges_the_magnitude_not_only_the_ratios():
    shipped = claims.claim2_spectrum_span(PRONY, PAPER)
    assert shipped.verdict == claims.REPRODUCED, shipped
    assert "sum G_i = 245.0 MPa" in shipped.measured and "248.1 MPa" in shipped.paper
    # every G_i (and so every E_i) times 10: same ratios, same spans, ten times the modulus
    tenfold = {
        **PRONY,
        "G_instantaneous": PRONY["G_eq"] + 10 * (PRONY["G_instantaneous"] - PRONY["G_eq"]),
        "E_neq": 10 * PRONY["E_neq"],
    }
    verdict = claims.claim2_spectrum_span(tenfold, PAPER)
    assert verdict.verdict != claims.REPRODUCED and "+887" in verdict.gap, verdict
    # ... and with a wrong tau span as well: not reproduced
    both = {**tenfold, "log10_tau_span_98_decades": 14.0}
    assert claims.claim2_spectrum_span(both, PAPER).verdict == claims.NOT


def test_claim2_with_a_zero_or_missing_tau_min_is_not_computed():
    for bad in (0.0, -1.0, None, float("nan")):
        assert claims.claim2_spectrum_span({**PRONY, "tau_min": bad}, PAPER).verdict == (
            claims.MISSING
        )


def test_claim3_fails_on_a_wrong_span():
    dma = {"transition": {"onset_C": 48.0, "end_C": 142.0, "end_rule": "fraction"}}
    assert claims.claim3_transition_span(dma, PAPER).verdict == claims.REPRODUCED
    dma["transition"]["end_C"] = 170.0
    assert claims.claim3_transition_span(dma, PAPER).verdict == claims.NOT


def _claim4(activation):
    return {
        "claim_4": {
            "programming_C": [85.0, 120.0, 155.0],
            "activation_C": activation,
            "increases_with_programming": bool(
                all(b > a for a, b in zip(activation, activation[1:], strict=False))
            ),
            "level": 0.1,
        }
    }


@pytest.mark.parametrize(
    ("activation", "verdict"),
    [
        ([56.5, 73.9, 115.6], claims.REPRODUCED),  # the shipped run
        ([41.0, 41.1, 41.2], claims.NOT),  # ordered, but no spacing and far from 80 at 120
        ([56.5, 75.0, 76.0], claims.PARTLY),  # 75 at Td 120, but a 1 degC step
        ([60.0, 95.0, 130.0], claims.PARTLY),  # well spaced, but 95 at Td 120 (paper 80)
        ([73.9, 56.5, 115.6], claims.NOT),  # order violated
    ],
)
def test_claim4_judges_spacing_and_scale(activation, verdict):
    got = claims.claim4_activation(_claim4(activation), PAPER)
    assert got.verdict == verdict, got
    assert "8.75 degC" in got.rule


def _claim5(peaks_increase=True, narrower=True):
    shape = {"peak_log10_tau": -3.0, "sd_decades": 1.5}
    return {
        "claim_5": {
            "per_programming": {"85": shape, "120": shape, "155": shape},
            "spectrum": {"sd_decades": 6.0},
            "peak_log10_tau_increases_with_programming": peaks_increase,
            "narrower_than_spectrum_sd_decades": narrower,
        }
    }


def test_claim5_fails_when_neither_holds():
    assert claims.claim5_stress_distribution(_claim5()).verdict == claims.REPRODUCED
    assert claims.claim5_stress_distribution(_claim5(False, True)).verdict == claims.PARTLY
    assert claims.claim5_stress_distribution(_claim5(False, False)).verdict == claims.NOT


def _claim6(partial=True, gain=True, slower=True):
    hold = {"temperature_C": 100.0, "recovery_end": 0.3, "recovery_during_hold": 0.02}
    return {
        "claim_6": {
            "holds": [hold],
            "partial_before_last": partial,
            "all_holds_gain": gain,
            "hold_rate_below_ramp_rate": slower,
        }
    }


def test_claim6_fails_when_the_holds_do_not_recover():
    assert claims.claim6_multi_stage(_claim6()).verdict == claims.REPRODUCED
    assert claims.claim6_multi_stage(_claim6(gain=False)).verdict == claims.PARTLY
    assert claims.claim6_multi_stage(_claim6(gain=False, slower=False)).verdict == claims.NOT


def test_claim7_fails_far_from_the_paper():
    block = {
        "separation_C": 120.0,
        "merge_C": 170.0,
        "separation_pair_coincides_at_first": True,
        "merge_pair_differs_then_merges": True,
    }
    assert claims.claim7_dual({"claim_7": {"strain": block}}, "strain", PAPER).verdict == (
        claims.NOT
    )
    block["merge_C"] = float("nan")
    assert claims.claim7_dual({"claim_7": {"strain": block}}, "strain", PAPER).verdict == (
        claims.NOT
    )


def test_claim8_fails_far_from_the_paper_even_in_order():
    seq = {"onset_C": 100, "most_open_C": 120, "most_closed_C": 150, "complete_C": 200}
    assert claims.claim8_membrane({"recovery": seq}, PAPER).verdict == claims.NOT


# --- circularity of claims 1-3 on a truth built from the paper's numbers ------------------
NAFION_TRUTH = {
    "modulus": {"truth_kappa": 744.4},
    "shift": {"T_ref_C": 160.0, "truth_log10a_at_T_ref": -0.0918400},
}


def test_circularity_is_detected_from_the_truth_and_shown_on_claims_1_to_3():
    note = claims.circularity_note(NAFION_TRUTH, PAPER)
    assert note.startswith("circular:") and "kappa = 744.4" in note and "eq. 10" in note
    verdicts = claims.with_circularity(
        [
            claims.claim1_moduli(PRONY, PAPER),
            claims.claim2_spectrum_span(PRONY, PAPER),
            claims.claim4_activation(_claim4([56.5, 73.9, 115.6]), PAPER),
        ],
        note,
    )
    assert [bool(v.note) for v in verdicts] == [True, True, False]


def test_a_truth_not_built_from_the_paper_is_not_circular():
    wlf = {
        "modulus": {"truth_kappa": 2058.8},
        "shift": {"T_ref_C": 117.5, "truth_log10a_at_T_ref": 0.0},
    }
    assert claims.circularity_note(wlf, PAPER) == ""
    assert claims.circularity_note({}, PAPER) == ""  # real data: no truth


def test_the_report_shows_the_circularity_on_the_claim_rows(tmp_path):
    config = yaml.safe_load(open("config.yaml"))
    inputs = ReportInputs(config=config, metrics={"prony": PRONY, "truth": NAFION_TRUTH})
    text = build_report(inputs)
    # Fig. 1's table (claims 1, 2), Fig. 3's (claim 3) and the table of all claims (1, 2, 3)
    assert text.count("circular: the synthetic specimen") == 6


def test_the_report_names_the_run_it_belongs_to():
    # After a failed later run the manifest is marked stale (tests/test_provenance.py); the
    # report names its own run so that a reader can tell it is not the later run's.
    config = yaml.safe_load(open("config.yaml"))
    validate(config, schema="workflow/schemas/config.schema.yaml")
    text = build_report(ReportInputs(config=config, run="0123456789abcdef"))
    assert "This report belongs to run 0123456789abcdef" in text
    assert "belongs to run" not in build_report(ReportInputs(config=config))
