"""The onset-sensitivity study: protocol variants and onset definitions (no FE run)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from smpvisco.analysis.studies.onset_sensitivity import (
    default_run_onsets,
    extrapolated_onset,
    onset_by_fraction,
    onset_rows,
)
from smpvisco.analysis.studies.onset_variants import VARIANTS, variant_section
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


def test_extrapolated_onset_of_a_kinked_curve():
    # flat start, then a ramp of slope -0.06 from 60 degC: the tangents meet at 60 exactly
    T = np.linspace(40.0, 100.0, 61)
    ar = np.interp(T, [40, 60, 85, 100], [3.0, 3.0, 1.5, 2.0])
    assert extrapolated_onset(T, ar, until_C=85.0) == pytest.approx(60.0, abs=1e-9)
    # a start slope of -0.01: the lines 3 - 0.01 (T - 40) and 3 - 0.06 (T - 60) meet at 64
    ar2 = np.interp(T, [40, 60, 85, 100], [3.0, 2.8, 1.3, 2.0])
    slope_line = 2.8 - 0.06 * (T - 60)
    assert np.allclose(ar2[20:46], slope_line[20:46])
    # 3 - 0.01 (T - 40) = 2.8 - 0.06 (T - 60)  ->  0.05 T = 3.2 - 3.0 ... solved exactly:
    expected = (2.8 + 0.06 * 60 - 3.0 - 0.01 * 40) / (0.06 - 0.01)
    assert extrapolated_onset(T, ar2, until_C=85.0) == pytest.approx(expected, abs=1e-9)
    assert math.isnan(extrapolated_onset(T[:2], ar[:2], until_C=85.0))


def test_default_run_onsets_rows(section):
    T = np.linspace(40.0, 170.0, 1301)
    ar = np.interp(T, [40, 60, 85, 125, 170], [3.0, 3.0, 1.5, 3.5, 1.0])
    rows = default_run_onsets(holes_frame(T, ar), section, fractions=(0.05,))
    assert [r["variant"] for r in rows] == [
        "default, onset_fraction 0.05",
        "default, extrapolated onset",
    ]
    assert rows[1]["onset_C"] == pytest.approx(60.0, abs=0.11)  # kink at 60 on a 0.1 grid
    assert rows[1]["most_closed_C"] == rows[0]["most_closed_C"]
