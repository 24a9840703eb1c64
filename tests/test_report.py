import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
import yaml  # noqa: E402
from snakemake.utils import validate  # noqa: E402

from smpvisco.analysis import claims  # noqa: E402
from smpvisco.reporting.report import ReportInputs, build_report, modelling_choices  # noqa: E402

PAPER = {
    "G_eq": 0.087,
    "kappa": 744.4,
    "transition_span_C": [50.0, 140.0],
    "tme_programming_C": [85.0, 120.0, 155.0],
    "dual_separation_C": 80.0,
    "dual_merge_C": 130.0,
    "membrane_sequence_C": [70.0, 85.0, 125.0, 170.0],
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
