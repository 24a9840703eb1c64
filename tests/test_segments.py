"""Segment targets (duration, end temperature, end strain, remaining load) of every segment
kind against values worked out by hand from the protocol definitions."""

import pytest

from smpvisco.mechanics.protocols import build_protocol
from smpvisco.mechanics.segments import SegmentTargets

SEGMENTS = build_protocol(
    "all_kinds",
    {
        "initial_temperature_C": 100.0,
        "segments": [
            {"name": "ramp_t", "kind": "strain_ramp", "strain_target": 0.3, "duration_s": 40.0},
            {
                "name": "ramp_r",
                "kind": "strain_ramp",
                "strain_target": -0.2,
                "strain_rate_per_s": 0.01,
            },
            {
                "name": "cool",
                "kind": "temperature_ramp",
                "temperature_target_C": 60.0,
                "rate_C_per_min": 10.0,
                "control": "strain",
            },
            {"name": "hold", "kind": "hold", "duration_s": 50.0, "control": "force"},
            {"name": "release", "kind": "release", "duration_s": 8.0},
            {"name": "jump", "kind": "strain_ramp", "strain_target": 0.1, "duration_s": 0.0},
        ],
    },
).segments
BY_NAME = {s.name: s for s in SEGMENTS}


def targets(name, T=80.0, strain=0.1):
    return SegmentTargets.of(BY_NAME[name], temperature_C=T, strain=strain)


def test_strain_ramp_with_duration():
    t = targets("ramp_t")
    assert (t.duration_s, t.strain_start, t.strain_end) == (40.0, 0.1, 0.3)
    assert t.temperature_start_C == t.temperature_end_C == 80.0
    assert t.strain_at(0.5) == pytest.approx(0.2, abs=1e-15)
    assert t.stretch_at(0.5) == pytest.approx(1.2, abs=1e-15)
    assert t.remaining_load_fraction(0.5) == 0.0


def test_strain_ramp_at_a_rate_lasts_the_strain_change_over_the_rate():
    # |-0.2 - 0.1| / 0.01 = 30 s; from another start strain it lasts |-0.2 - 0.05| / 0.01
    assert targets("ramp_r").duration_s == pytest.approx(30.0, rel=1e-14)
    assert targets("ramp_r", strain=0.05).duration_s == pytest.approx(25.0, rel=1e-14)
    assert targets("ramp_r").strain_end == -0.2


def test_temperature_ramp_goes_to_its_target_and_keeps_the_strain():
    # the duration was fixed when the protocol was read: |60 - 100| / 10 degC/min = 240 s
    t = targets("cool", T=100.0)
    assert t.duration_s == pytest.approx(240.0, rel=1e-14)
    assert (t.temperature_start_C, t.temperature_end_C) == (100.0, 60.0)
    assert t.temperature_at(0.25) == pytest.approx(90.0, abs=1e-12)
    assert t.temperature_change_C == -40.0
    assert t.strain_end == t.strain_start == 0.1 and t.strain_change == 0.0


def test_hold_keeps_temperature_and_strain():
    t = targets("hold")
    assert t.duration_s == 50.0
    assert (t.temperature_end_C, t.strain_end) == (80.0, 0.1)
    assert t.temperature_at(0.7) == 80.0 and t.strain_at(0.7) == 0.1


def test_release_ramps_the_start_load_to_zero():
    t = targets("release")
    assert t.duration_s == 8.0
    assert [t.remaining_load_fraction(s) for s in (0.0, 0.25, 1.0)] == [1.0, 0.75, 0.0]
    assert (t.temperature_end_C, t.strain_end) == (80.0, 0.1)


def test_zero_length_strain_jump():
    t = targets("jump", strain=0.0)
    assert t.duration_s == 0.0 and t.strain_end == 0.1
    assert t.strain_at(1.0) == 0.1
