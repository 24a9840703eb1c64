"""Fig. 8 reads its panels and temperature marks from the membrane protocol."""

import pytest
import yaml
from snakemake.utils import validate

from smpvisco.mechanics.protocols import build_protocol
from smpvisco.reporting.membrane_plots import fig8_marks


def _spec(T_release, T_end):
    return {
        "initial_temperature_C": 150.0,
        "segments": [
            {"name": "squash", "kind": "strain_ramp", "strain_target": -0.2, "duration_s": 10.0},
            {"name": "cool", "kind": "temperature_ramp", "temperature_target_C": T_release,
             "rate_C_per_min": 6.0, "control": "strain"},
            {"name": "let_go", "kind": "release", "duration_s": 5.0},
            {"name": "warm", "kind": "temperature_ramp", "temperature_target_C": T_end,
             "rate_C_per_min": 1.0, "control": "force"},
        ],
    }  # fmt: skip


def test_marks_follow_the_protocol_not_fixed_numbers():
    programming, marks = fig8_marks(build_protocol("m", _spec(35.0, 165.0)), "warm", [90.0])
    assert programming == ["squash", "let_go"]
    assert marks == [35.0, 90.0, 165.0]
    with pytest.raises(ValueError, match="no segment 'heat'"):
        fig8_marks(build_protocol("m", _spec(35.0, 165.0)), "heat", [])


def test_default_config_gives_the_paper_marks():
    config = yaml.safe_load(open("config.yaml"))
    validate(config, schema="workflow/schemas/config.schema.yaml")  # the workflow's defaults
    section = config["membrane"]
    programming, marks = fig8_marks(
        build_protocol("membrane", section["protocol"]),
        section["recovery_segment"],
        section["output"]["recovery_snapshots_C"],
    )
    assert programming == ["compress_160", "stretch_120", "compress_80", "release"]
    assert marks[0] == 40.0 and marks[-1] == 170.0
