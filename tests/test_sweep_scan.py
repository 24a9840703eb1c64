"""The vectorised sweep scan returns the per-shift loop's choice (frequency route)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from smpvisco.identification.shift import frequency
from smpvisco.identification.shift.sweep_scan import scan_shift

PYVISCO = Path(__file__).parent / "data" / "pyvisco"


def pyvisco_sweeps():
    d = pd.read_csv(
        PYVISCO / "freq_user_raw.csv", skiprows=[1], skipinitialspace=True, encoding="utf-8-sig"
    )
    frame = pd.DataFrame(
        {
            "segment": d["Set"].astype(str),
            "temperature_C": d.groupby("Set")["T"].transform("mean"),
            "omega_rad_s": 2 * np.pi * d["f"],
            "storage_MPa": d["E_stor"],
            "loss_MPa": d["E_loss"],
        }
    )
    return frequency._sweeps(frame, "pyvisco sweeps")


@pytest.mark.parametrize("min_points", [2, 4])
def test_vectorised_scan_equals_the_loop_on_real_sweeps(min_points):
    sweeps = pyvisco_sweeps()[::4]  # every 4th isotherm: pairs with little overlap too
    for a, b in zip(sweeps[:-1], sweeps[1:], strict=True):
        loop = frequency._scan(a, b, min_points, 0.01, "test")
        # the same grid and objective; the sums differ only in summation order (1e-16
        # relative), far below the objective's differences between grid points
        assert scan_shift(a, b, min_points, 0.01) == pytest.approx(loop, abs=1e-12)


def test_no_overlap_gives_none():
    sweeps = pyvisco_sweeps()
    assert scan_shift(sweeps[0], sweeps[1], 100, 0.01) is None
