"""The paper is a layer: the schema's defaults fit any material, config.yaml sets the
paper's values explicitly, and a claim whose paper value is absent is not applicable; a
config without a paper layer gives a report without paper claims."""

from pathlib import Path

import pytest
import yaml
from snakemake.utils import validate

from smpvisco.analysis.claims import verdicts as claims
from smpvisco.core.config_rules import check_config, complete_config, has_paper_layer
from smpvisco.core.errors import InputError
from smpvisco.reporting.report import all_verdicts, build_report, report_title
from smpvisco.reporting.report_inputs import ReportInputs

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = str(ROOT / "workflow/schemas/config.schema.yaml")
MINIMAL = {
    "base": None,
    "dataset": {
        "name": "my_polymer",
        "format": "segments",
        "path": str(ROOT / "data/raw/virtual_wlf/relaxation"),
    },
    "mastercurve": {"T_ref": 117.5},
}
PRONY = {"G_eq": 0.08757, "kappa": 734.9}


def standalone(**sections) -> dict:
    config = yaml.safe_load(yaml.safe_dump({**MINIMAL, **sections}))
    validate(config, schema=SCHEMA)
    return complete_config(config)


def test_schema_defaults_are_generic():
    config = standalone()
    assert config["mastercurve"]["selected_fit"] == "best"
    assert (config["dma"]["T_min"], config["dma"]["T_max"]) == (None, None)
    assert config["paper"] == {} and not has_paper_layer(config)
    assert not config["stages"]["strips"] and not config["stages"]["membrane"]
    assert config["prony_least_squares"]["card"]
    assert config["evaluation"]["truth"] is None and config["dataset"]["temperature_sweep"] is None
    assert config["report"]["configuration"] == "my_polymer"  # no Nafion stability baseline


def test_the_reproduction_config_sets_the_paper_layer_explicitly():
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    assert config["mastercurve"]["selected_fit"] == "polynomial"
    assert (config["dma"]["T_min"], config["dma"]["T_max"]) == (40.0, 172.0)
    assert config["paper"]["G_eq"] == 0.087 and config["paper"]["kappa"] == 744.4
    assert config["prony_least_squares"]["card"] is False
    assert config["stages"]["strips"] and config["stages"]["membrane"]
    assert config["report"]["configuration"] == "default"


def test_T_ref_must_be_given():
    config = {k: v for k, v in MINIMAL.items() if k != "mastercurve"} | {"mastercurve": {}}
    with pytest.raises(Exception, match="T_ref"):
        validate(config, schema=SCHEMA)


def test_every_paper_value_may_be_null():
    config = standalone(paper={"G_eq": None, "kappa": 744.4, "shift_polynomial": None})
    assert has_paper_layer(config)
    assert not has_paper_layer(standalone(paper={"G_eq": None}))
    assert standalone(paper=None)["paper"] == {}


def test_strips_without_protocols_are_refused_before_any_job():
    with pytest.raises(InputError, match="stages.strips is on but no protocols"):
        check_config(standalone(stages={"strips": True}))


def test_a_claim_without_its_paper_value_is_not_applicable():
    partial = {"G_eq": None, "kappa": 744.4}
    verdict = claims.claim1_moduli(PRONY, partial)
    assert verdict.verdict == claims.REPRODUCED and "G_eq" not in verdict.measured
    none = claims.claim1_moduli(PRONY, {"G_eq": None})
    assert none.verdict == claims.NOT_APPLICABLE and "paper.G_eq" in none.note
    assert claims.claim3_transition_span({}, {}).verdict == claims.NOT_APPLICABLE
    assert claims.claim8_membrane({}, {}).verdict == claims.NOT_APPLICABLE
    assert claims.claim4_activation({}, {"tme_programming_C": [85.0]}).verdict == (
        claims.NOT_APPLICABLE
    )
    dual = claims.claim7_dual({}, "strain", {})
    assert dual.verdict == claims.NOT_APPLICABLE and dual.variant == "strain"


def test_without_a_paper_layer_the_report_has_no_claims():
    config = standalone()
    inputs = ReportInputs(config=config, metrics={"prony": PRONY})
    assert all_verdicts(inputs) == []
    text = build_report(inputs)
    assert "<title>my_polymer: DMA identification" in text
    assert "Claims of the paper" not in text and "The paper:" not in text
    assert "Nafion" not in text
    assert "measured temperatures" in text  # the run's own ranges


def test_with_the_paper_layer_the_title_names_the_dataset_and_the_paper():
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    validate(config, schema=SCHEMA)
    assert report_title(complete_config(config)) == (
        "virtual_nafion: the method of Xiao, Guo & Nguyen (RSC Adv. 2015) and its claims"
    )
    verdicts = all_verdicts(ReportInputs(config=config, metrics={"prony": PRONY}))
    assert [v.number for v in verdicts][:3] == [1, 2, 3]
