"""The onset-sensitivity study: protocol variants and onset definitions (no FE run)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from smpvisco.analysis.onset_sensitivity import (
    VARIANTS,
    onset_by_fraction,
    onset_rows,
    variant_section,
)
from smpvisco.mechanics.protocols import build_protocol

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def section():
    return yaml.safe_load((ROOT / "config.yaml").read_text())["membrane"]


def test_variants_change_one_thing_and_stay_valid(section):
    before = [s["name"] for s in section["protocol"]["segments"]]
    for name, changes in VARIANTS.items():
        out = variant_section(section, **changes)
        build_protocol("membrane", out["protocol"], source=name)  # raises on a bad protocol
        assert [s["name"] for s in section["protocol"]["segments"]] == before  # not modified
    default = variant_section(section)
    assert default == section
    release = variant_section(section, release_duration_s=6.0)["protocol"]["segments"]
    assert [s["duration_s"] for s in release if s["kind"] == "release"] == [6.0]
    held = variant_section(section, programming_hold_s=300.0)["protocol"]["segments"]
    names = [s["name"] for s in held]
    for ramp in (s["name"] for s in section["protocol"]["segments"] if s["kind"] == "strain_ramp"):
        assert names[names.index(ramp) + 1] == f"hold_{ramp}"
    fixed = variant_section(section, fixing_hold_s=3000.0)["protocol"]["segments"]
    i = [s["kind"] for s in fixed].index("release")
    assert fixed[i - 1] == {
        "name": "hold_before_release",
        "kind": "hold",
        "control": "strain",
        "duration_s": 3000.0,
    }
    rest = variant_section(section, rest_after_release_s=3000.0)["protocol"]["segments"]
    i = [s["kind"] for s in rest].index("release")
    assert rest[i + 1]["control"] == "force" and rest[i + 2]["name"] == "heat"


def holes_frame(T, ar):
    """holes.csv of a run: step 0 (undeformed, AR 1), the end of the release, the heating."""
    steps = np.arange(len(T) + 2)
    temps = np.concatenate([[160.0, 40.0], T])
    aspect = np.concatenate([[1.0, ar[0]], ar])
    segment = ["start", "release"] + ["heat"] * len(T)
    return pd.DataFrame(
        {"step": steps, "temperature_C": temps, "aspect_ratio": aspect, "segment": segment}
    )


def test_onset_by_fraction_on_a_known_curve(section):
    T = np.linspace(40.0, 170.0, 1301)
    ar = np.interp(T, [40, 60, 85, 125, 170], [3.0, 3.0, 1.5, 3.5, 1.0])
    rows = onset_by_fraction(holes_frame(T, ar), section, fractions=(0.05, 0.5))
    # |AR - 3| reaches f x 2 (its largest change) at 60 + 2 f / (1.5 / 25) degC on this ramp;
    # linear interpolation on a 0.1 degC grid is exact on a linear piece
    for row, f in zip(rows, (0.05, 0.5), strict=True):
        assert row["onset_fraction"] == f
        assert row["onset_C"] == pytest.approx(60 + 2 * f / 0.06, abs=1e-9)
    assert rows[0]["most_closed_C"] == pytest.approx(125.0, abs=0.11)


def test_onset_rows_shift_from_default():
    recoveries = {"default": {"onset_C": 48.6, "most_open_C": 82.0}, "x": {"onset_C": 51.0}}
    rows = {r["variant"]: r for r in onset_rows(recoveries)}
    assert rows["x"]["shift_onset_C"] == pytest.approx(2.4)
    assert rows["default"]["shift_onset_C"] == 0.0
    assert math.isnan(rows["x"]["shift_most_open_C"])
