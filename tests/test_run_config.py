"""The Snakefile's one configuration call: checks, resolved paths and the run's plan."""

from __future__ import annotations

import copy
import subprocess
from pathlib import Path

import pytest
import yaml
from helpers.workflow import SNAKEMAKE, make_workdir

from smpvisco.analysis.checks.run_config import RunPlan, prepare_config
from smpvisco.core.errors import InputError

REPO = Path(__file__).resolve().parents[1]


def reproduction_config() -> dict:
    return yaml.safe_load((REPO / "config.yaml").read_text())


def standalone_config() -> dict:
    return yaml.safe_load((REPO / "tests/config.virtual_acrylate.yaml").read_text())


def test_the_reproduction_builds_every_part(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # relative paths exist only from the project
    config = reproduction_config()
    plan = prepare_config(config, REPO)
    assert plan == RunPlan(strips=True, membrane=True, uncertainty=True, truth=True)
    assert plan.strip_bands and plan.membrane_bands
    assert Path(config["dataset"]["path"]) == REPO / "data/raw/virtual_nafion/relaxation"
    assert Path(config["evaluation"]["truth"]).is_file()


def test_a_standalone_config_gets_the_sections_its_parts_off_do_not_need(monkeypatch):
    monkeypatch.chdir(REPO)
    config = standalone_config()
    plan = prepare_config(config, REPO)
    assert not (plan.strips or plan.membrane) and plan.truth and plan.uncertainty
    assert not plan.runs("strip_bands") and plan.runs("identification")
    # every rule is defined in every run: the sections their definitions read exist
    assert config["protocols"] == {}
    assert config["membrane"]["solver"]["threads"] >= 1
    assert config["membrane"]["mesh_key"] == "mesh"


def test_an_omitted_section_of_a_part_that_runs_is_refused(monkeypatch):
    monkeypatch.chdir(REPO)
    config = standalone_config()
    config["stages"] = {"strips": True}
    with pytest.raises(InputError, match="stages.strips"):
        prepare_config(config, REPO)


def test_a_schema_error_is_one_line_naming_the_key(monkeypatch):
    monkeypatch.chdir(REPO)
    config = reproduction_config()
    config["prony"]["n_terms"] = 1
    with pytest.raises(InputError) as error:
        prepare_config(config, REPO)
    assert str(error.value).startswith("config:prony.n_terms: 1 is less than the minimum")


def test_a_bad_protocol_is_named_before_the_schema_runs(monkeypatch):
    monkeypatch.chdir(REPO)
    config = reproduction_config()
    family = next(iter(config["protocols"]))
    broken = copy.deepcopy(config)
    broken["protocols"][family]["segments"][0]["kind"] = "levitate"
    with pytest.raises(InputError, match=family):
        prepare_config(broken, REPO)


@pytest.mark.slow
@pytest.mark.workflow  # starts Snakemake
def test_a_target_of_a_part_that_is_off_names_its_switch(tmp_path):
    """Every rule is defined in every run; a target of a part this run does not build
    (Fig. 4 without strips) stops the DAG with one line naming the config key."""
    make_workdir(tmp_path, profile=False)
    out = subprocess.run(
        [SNAKEMAKE, "-n", "fig4", "--configfile", "tests/config.virtual_acrylate.yaml"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode != 0
    text = out.stdout + out.stderr
    assert "InputError: config:stages.strips: this target is built only with stages.strips" in text
