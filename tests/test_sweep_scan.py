"""The vectorised sweep scan returns the per-shift loop's choice (frequency route)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from smpvisco.identification.shift import frequency
from smpvisco.identification.shift.sweep_scan import _side, scan_shift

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


def _side_everywhere(x, y, x_other, splines_other, shifts, scale):
    """The per-shift sums with the splines evaluated at every (clipped) point and the
    outside ones zeroed afterwards: the form _side replaces."""
    u = x[None, :] - shifts[:, None]
    inside = (u >= x_other[0]) & (u <= x_other[-1])
    clipped = np.clip(u, x_other[0], x_other[-1])
    total = np.zeros(shifts.size)
    for c, spline in enumerate(splines_other):
        res = np.where(inside, (y[c][None, :] - spline(clipped)) / scale[c], 0.0)
        total += np.sum(res * res, axis=1)
    return total, np.count_nonzero(inside, axis=1)


def test_sums_over_the_inside_points_are_those_over_all_points_bit_for_bit():
    sweeps = pyvisco_sweeps()
    for a, b in zip(sweeps[:-1], sweeps[1:], strict=True):
        grid = np.arange(a.x[0] - b.x[-1], a.x[-1] - b.x[0] + 0.005, 0.01)
        for shifts in (grid, -grid, grid[:7]):
            for args in ((a.x, a.y, b.x, b.splines), (b.x, b.y[:1], a.x, a.splines[:1])):
                new, old = _side(*args, shifts, a.sigma), _side_everywhere(*args, shifts, a.sigma)
                np.testing.assert_array_equal(new[0], old[0])
                np.testing.assert_array_equal(new[1], old[1])
