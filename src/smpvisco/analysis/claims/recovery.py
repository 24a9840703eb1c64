"""Recovery metrics of a strip run (a frame of ``smpvisco.mechanics.uniaxial``).

Metrics (``recovery_metrics``) of a free-recovery run, with eps_fixed the strain at the end
of the unloading segment and eps_before the strain just before it:

    shape fixity      R_f = eps_fixed / eps_before
    recovery ratio    R(t) = (eps_fixed - eps(t)) / eps_fixed            (during recovery)
    T_10, T_50, T_90  temperatures at which R first reaches 10 %, 50 %, 90 %
    T_peak_rate       temperature of the largest dR/dT on the (monotone) heating segments,
                      dR/dT from R resampled on a uniform T grid and smoothed over a window
    R_final           R at the end of the run
and per hold segment after unloading: R at the end of the hold and the recovery gained
during the hold (the slow creep-like recovery of the multi-stage experiment).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError


def _first_crossing(x, y, level):
    """x at which y first reaches ``level`` (linear interpolation), NaN if never."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    above = np.nonzero(y >= level)[0]
    if above.size == 0:
        return float("nan")
    j = above[0]
    if j == 0:
        return float(x[0])
    y0, y1 = y[j - 1], y[j]
    return float(x[j - 1] + (level - y0) / (y1 - y0) * (x[j] - x[j - 1]))


def recovery_phase(frame: pd.DataFrame, unload_segment: str = "unload") -> pd.DataFrame:
    """Rows from the end of the unloading segment on (the free-recovery part of a run)."""
    if unload_segment not in set(frame["segment"]):
        raise InputError("recovery frame", f"no segment named {unload_segment!r}", "segment")
    idx = np.nonzero((frame["segment"] == unload_segment).to_numpy())[0]
    return frame.iloc[idx[-1] :].reset_index(drop=True)


def recovery_ratio(frame: pd.DataFrame, unload_segment: str = "unload") -> pd.Series:
    phase = recovery_phase(frame, unload_segment)
    eps_fixed = phase["strain"].iloc[0]
    return (eps_fixed - phase["strain"]) / eps_fixed


def _smoothed_rate(T, R, smoothing_C, grid_C):
    """dR/dT on a uniform grid, from R(T) (T increasing) smoothed by a moving average."""
    grid = np.arange(T[0], T[-1] + 0.5 * grid_C, grid_C)
    if grid.size < 3:
        return grid, np.full(grid.shape, np.nan)
    Rg = np.interp(grid, T, R)
    rate = np.gradient(Rg, grid)
    width = max(1, int(round(smoothing_C / grid_C)))
    if width > 1:
        kernel = np.ones(width) / width
        padded = np.pad(rate, (width // 2, width - 1 - width // 2), mode="edge")
        rate = np.convolve(padded, kernel, mode="valid")
    return grid, rate


def recovery_metrics(
    frame: pd.DataFrame,
    unload_segment: str = "unload",
    levels=(0.1, 0.5, 0.9),
    smoothing_C: float = 3.0,
    grid_C: float = 0.25,
) -> dict:
    """Fixity, recovery temperatures, peak-rate temperature, final and per-hold recovery."""
    seg = frame["segment"].to_numpy()
    idx_unload = np.nonzero(seg == unload_segment)[0]
    if idx_unload.size == 0:
        raise InputError("recovery frame", f"no segment named {unload_segment!r}", "segment")
    eps_before = float(frame["strain"].iloc[max(idx_unload[0] - 1, 0)])
    phase = frame.iloc[idx_unload[-1] :].reset_index(drop=True)
    eps_fixed = float(phase["strain"].iloc[0])
    R = ((eps_fixed - phase["strain"]) / eps_fixed).to_numpy()
    T = phase["temperature_C"].to_numpy()
    out = {
        "strain_before_unloading": eps_before,
        "strain_fixed": eps_fixed,
        "shape_fixity": eps_fixed / eps_before if eps_before != 0 else float("nan"),
        "recovery_final": float(R[-1]),
    }
    for level in levels:
        out[f"T_recovery_{int(round(100 * level))}_C"] = _first_crossing(T, R, level)

    # Peak rate over the heating ramps only (T strictly increasing within them).
    best_rate, best_T = -np.inf, float("nan")
    kinds = phase["segment_kind"].to_numpy()
    names = phase["segment"].to_numpy()
    for name in pd.unique(names):
        mask = (names == name) & (kinds == "temperature_ramp")
        if mask.sum() < 3:
            continue
        Ts, Rs = T[mask], R[mask]
        if not np.all(np.diff(Ts) > 0):
            continue
        grid, rate = _smoothed_rate(Ts, Rs, smoothing_C, grid_C)
        if np.all(np.isnan(rate)):
            continue
        j = int(np.nanargmax(rate))
        if rate[j] > best_rate:
            best_rate, best_T = float(rate[j]), float(grid[j])
    out["T_peak_rate_C"] = best_T
    out["peak_rate_per_C"] = best_rate if np.isfinite(best_rate) else float("nan")

    holds = {}
    for name in pd.unique(names):
        mask = (names == name) & (kinds == "hold")
        if not mask.any() or name == unload_segment:
            continue
        i = np.nonzero(mask)[0]
        start = R[i[0] - 1] if i[0] > 0 else R[i[0]]
        holds[name] = {
            "temperature_C": float(T[i[-1]]),
            "recovery_end": float(R[i[-1]]),
            "recovery_during_hold": float(R[i[-1]] - start),
        }
    out["holds"] = holds
    return out


MEASURES = ("strain", "recovered_strain", "recovery_ratio")


def _curve(curve, column):
    """(T, value) arrays from a DataFrame (temperature_C and ``column``) or a (T, y) tuple."""
    if isinstance(curve, pd.DataFrame):
        if column not in curve:
            raise InputError("recovery curve", f"no column {column!r}", column)
        return curve["temperature_C"].to_numpy(float), curve[column].to_numpy(float)
    T, y = curve
    return np.asarray(T, float), np.asarray(y, float)


def _common_grid(curve_a, curve_b, grid_C, column):
    Ta, ea = _curve(curve_a, column)
    Tb, eb = _curve(curve_b, column)
    for T in (Ta, Tb):
        if T.size < 2 or not np.all(np.diff(T) > 0):
            raise InputError(
                "recovery curve",
                "temperature must increase strictly (pass the heating segment only)",
                "temperature_C",
            )
    lo, hi = max(Ta[0], Tb[0]), min(Ta[-1], Tb[-1])
    if hi <= lo:
        raise InputError(
            "recovery curve", "the two curves share no temperature range", "temperature_C"
        )
    grid = np.arange(lo, hi + 0.5 * grid_C, grid_C)
    grid = grid[grid <= hi]
    return grid, np.abs(np.interp(grid, Ta, ea) - np.interp(grid, Tb, eb))


def separation_temperature(
    curve_a, curve_b, threshold: float, grid_C: float = 0.1, column: str = "strain"
) -> float:
    """First temperature at which |y_a - y_b| exceeds ``threshold`` (NaN if never).

    Curves are heating segments (see :func:`heating_curve`) compared on ``column``
    (one of MEASURES), or (T, y) tuples; T must increase strictly.
    """
    grid, diff = _common_grid(curve_a, curve_b, grid_C, column)
    return _first_crossing(grid, diff, threshold) if np.any(diff > threshold) else float("nan")


def merge_temperature(
    curve_a, curve_b, threshold: float, grid_C: float = 0.1, column: str = "strain"
) -> float:
    """First temperature after which |y_a - y_b| stays within ``threshold``.

    NaN if the curves are still apart at the end of the common range; the start of the
    range if they never differ by more than the threshold.
    """
    grid, diff = _common_grid(curve_a, curve_b, grid_C, column)
    apart = np.nonzero(diff > threshold)[0]
    if apart.size == 0:
        return float(grid[0])
    j = apart[-1]
    if j == grid.size - 1:
        return float("nan")
    d0, d1 = diff[j], diff[j + 1]
    return float(grid[j] + (d0 - threshold) / (d0 - d1) * (grid[j + 1] - grid[j]))


def heating_curve(frame: pd.DataFrame, segment: str) -> pd.DataFrame:
    """The rows of one (heating) segment, preceded by the state it starts from.

    Adds ``recovered_strain`` = eps_start - eps and ``recovery_ratio`` = that / eps_start,
    eps_start being the strain at the start of the segment (the fixed strain when the
    segment follows the unloading).
    """
    idx = np.nonzero((frame["segment"] == segment).to_numpy())[0]
    if idx.size == 0:
        raise InputError("recovery frame", f"no segment named {segment!r}", "segment")
    rows = frame.iloc[max(idx[0] - 1, 0) : idx[-1] + 1].reset_index(drop=True).copy()
    eps0 = rows["strain"].iloc[0]
    rows["recovered_strain"] = eps0 - rows["strain"]
    rows["recovery_ratio"] = rows["recovered_strain"] / eps0 if eps0 != 0 else np.nan
    return rows
