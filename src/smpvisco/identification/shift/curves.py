"""Time-domain segments as curves and the mismatch of a pair of them.

Convention (:mod:`smpvisco.identification.shift.function`): reduced time t_r = t / a(T), so
on the log-log plane a segment measured at T is moved left by log10 a(T):
log10 t_r = log10 t - log10 aT.

Segment model.  Segment i has resampled points x = log10 t, y = log10 E (from
:mod:`smpvisco.identification.segments`) and is represented between its first and last
point by the not-a-knot cubic spline f_i through them.  Interpolation keeps noiseless data
exact (error O(h^4) for point spacing h); the noise was already reduced by the
log-binning.  A least-squares polynomial p_i of degree <= 5 in x is the segment's smooth
model: its RMS residual (dof-corrected) is the noise level sigma_i (log10 E per point;
floored at 0.1 x the median over the segments so that one unusually smooth segment cannot
dominate; or given by the caller), and its slope p_i' weights the residuals (below).

Pair mismatch.  For segments i, j and d = log10 a_i - log10 a_j, the residuals are the
vertical distances in the log-log plane of each segment's points from the other's spline::

    r = (y_ik - f_j(x_ik - d)) / s_ij   for the points of i inside the range of j,
    r = (y_jk - f_i(x_jk + d)) / s_ij   for the points of j inside the range of i,

with s_ij = sqrt(sigma_i^2 + sigma_j^2).  A vertical distance weighs flat stretches of the
curves (which carry little information about a horizontal shift) automatically low,
where a horizontal distance (log t as a function of log E) would blow up; it stays well
defined with noise at the low-modulus end, where E is nearly flat.
Neighbour pairs: a grid scan of the mean squared residual over all shifts with >=
``min_overlap_points`` points of each segment in the overlap (robust start, no local
minimum trap), then Newton on the fixed overlap set, repeated until the set no longer
changes.

Estimating equation.  The least-squares condition J^T r = 0 with J = dr/dd would use the
derivative of a spline through noisy points, whose noise (sigma / h for spacing h) can
exceed the true slope in flat stretches; it inflates the apparent curvature J^T J, so the
error of the shift is larger than J^T J suggests (by 1.45 x in the Monte-Carlo test of
tests/test_tts.py).  The shift therefore solves W^T r(d) = 0 with W the same residual
derivative taken from the smooth models (W = p_j'(x_ik - d) / s_ij, -p_i'(x_jk + d) /
s_ij): Gauss-Newton with a smoothed Jacobian.  At noise-free data r = 0 at the true shift
whatever W is, so the recovery stays exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from smpvisco.core.errors import InputError
from smpvisco.identification.shift.pair_profile import profile_interval
from smpvisco.identification.shift.pairs import PairTerms, solve_on_overlap

REQUIRED_COLUMNS = ("segment", "temperature_C", "time_s", "modulus_MPa")


# Degree of the smooth polynomial model of a segment (noise estimate and slope weights).
_SMOOTH_DEGREE = 5


# Floors, as fractions of the median over segments (see docstring).
_NOISE_FLOOR = 0.1


@dataclass(frozen=True)
class Curve:
    label: object
    temperature: float
    x: np.ndarray  # log10 t, increasing
    y: np.ndarray  # log10 E
    sigma: float  # noise of y per point
    offset: int  # index of the first point in the stacked data vector
    spline: CubicSpline
    basis: CubicSpline  # spline of the identity: basis(u) @ y == spline(u)
    slope: np.polynomial.Polynomial  # smooth d(log E)/d(log t), weights the residuals
    curvature: np.polynomial.Polynomial  # its derivative: how the weights move with a shift


def curves_from_frame(df: pd.DataFrame, source: str, noise) -> list[Curve]:
    values = _checked_columns(df, source)
    raw = _segment_points(df, values, source)
    smooth = [_smooth_fit(x, y) for _, _, x, y in raw]
    sig = _noise_levels(raw, smooth, noise, source)
    curves, offset = [], 0
    for (label, T, x, y), s, fit in zip(raw, sig, smooth, strict=True):
        curves.append(
            Curve(
                label,
                T,
                x,
                y,
                float(s),
                offset,
                CubicSpline(x, y),
                CubicSpline(x, np.eye(x.size)),
                fit.deriv(),
                fit.deriv(2),
            )
        )
        offset += x.size
    return curves


def _checked_columns(df: pd.DataFrame, source: str) -> dict:
    """The numeric columns of ``df`` as float arrays, after checking they are valid."""
    if not isinstance(df, pd.DataFrame):
        raise InputError(source, "segments must be a pandas DataFrame")
    for name in REQUIRED_COLUMNS:
        if name not in df.columns:
            raise InputError(source, "missing column", where=f"column {name!r}")
    if len(df) == 0:
        raise InputError(source, "no rows")
    values = {}
    for name in REQUIRED_COLUMNS[1:]:
        v = pd.to_numeric(df[name], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(v) | ((v <= 0) if name != "temperature_C" else False))
        if bad.size:
            # +2: the header is line 1 of the CSV this frame usually comes from.
            raise InputError(
                source,
                f"invalid value {df[name].iloc[bad[0]]!r} (needs a finite"
                f"{'' if name == 'temperature_C' else ', positive'} number)",
                where=f"row {bad[0] + 2}, column {name!r}",
            )
        values[name] = v
    return values


def _segment_points(df: pd.DataFrame, values: dict, source: str) -> list[tuple]:
    """(label, mean temperature, log10 t, log10 E) per segment, sorted by temperature."""
    codes, labels = pd.factorize(df["segment"])
    if labels.size < 2:
        raise InputError(source, "at least two segments are needed for shifting")
    raw = []
    for code, label in enumerate(labels):
        take = np.flatnonzero(codes == code)
        order = take[np.argsort(values["time_s"][take], kind="stable")]
        x = np.log10(values["time_s"][order])
        if np.any(np.diff(x) <= 0):
            raise InputError(source, f"segment {label!r}: repeated time", where="column 'time_s'")
        if x.size < 4:
            raise InputError(source, f"segment {label!r}: {x.size} points, at least 4 needed")
        raw.append(
            (
                label,
                float(np.mean(values["temperature_C"][take])),
                x,
                np.log10(values["modulus_MPa"][order]),
            )
        )
    raw.sort(key=lambda item: item[1])
    temps = np.array([r[1] for r in raw])
    close = np.flatnonzero(np.diff(temps) <= 1e-9 * max(1.0, np.max(np.abs(temps))))
    if close.size:
        a, b = raw[close[0]], raw[close[0] + 1]
        raise InputError(source, f"segments {a[0]!r} and {b[0]!r} are both at {a[1]:.6g} degC")
    return raw


def _noise_levels(raw, smooth, noise, source: str) -> np.ndarray:
    """Noise of log10 E per point and segment: given by ``noise`` or estimated (floored)."""
    if noise is None:
        sig = np.array(
            [_noise_estimate(x, y, fit) for (_, _, x, y), fit in zip(raw, smooth, strict=True)]
        )
        positive = sig[sig > 0]
        floor = _NOISE_FLOOR * np.median(positive) if positive.size else 1.0
        return np.maximum(sig, max(floor, 1e-12))
    try:
        sig = np.array([float(noise[label]) for label, *_ in raw])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(source, f"noise level missing or invalid for a segment: {exc}") from None
    if not np.all(np.isfinite(sig) & (sig > 0)):
        raise InputError(source, "noise levels must be finite and positive")
    return sig


def _smooth_fit(x, y) -> np.polynomial.Polynomial:
    return np.polynomial.Polynomial.fit(x, y, min(_SMOOTH_DEGREE, x.size - 2))


def _noise_estimate(x, y, fit) -> float:
    ssr = float(np.sum((y - fit(x)) ** 2))
    return math.sqrt(ssr / (x.size - fit.degree() - 1))


def overlap_masks(ci: Curve, cj: Curve, d: float):
    xi, xj = ci.x - d, cj.x + d
    return (xi >= cj.x[0]) & (xi <= cj.x[-1]), (xj >= ci.x[0]) & (xj <= ci.x[-1])


def pair_eval(
    ci: Curve, cj: Curve, d: float, masks, data_jacobian: bool = False, weight_slope=False
):
    """:class:`~smpvisco.identification.shift.pairs.PairTerms`: weighted residuals r, dr/dd,
    the smoothed dr/dd (W, module docstring), dr/dy (``data_jacobian``) and dW/dd
    (``weight_slope``, for the pair solve's Newton slope)."""
    mi, mj = masks
    s = math.hypot(ci.sigma, cj.sigma)
    ui, uj = ci.x[mi] - d, cj.x[mj] + d
    r = np.concatenate([ci.y[mi] - cj.spline(ui), cj.y[mj] - ci.spline(uj)]) / s
    jac = np.concatenate([cj.spline(ui, 1), -ci.spline(uj, 1)]) / s
    smooth = np.concatenate([cj.slope(ui), -ci.slope(uj)]) / s
    dy = _data_jacobian(ci, cj, masks, ui, uj, s) if data_jacobian else None
    dw = None
    if weight_slope:  # dui/dd = -1, duj/dd = +1
        dw = -np.concatenate([cj.curvature(ui), ci.curvature(uj)]) / s
    return PairTerms(r, jac, smooth, dy, dw)


def _data_jacobian(ci: Curve, cj: Curve, masks, ui, uj, s):
    mi, mj = masks
    ni, na = ci.x.size, ui.size
    dy = np.zeros((na + uj.size, ni + cj.x.size))
    dy[np.arange(na), np.flatnonzero(mi)] = 1.0 / s
    dy[:na, ni:] = -cj.basis(ui) / s
    dy[na + np.arange(uj.size), ni + np.flatnonzero(mj)] = 1.0 / s
    dy[na:, :ni] = -ci.basis(uj) / s
    return dy


def mismatch_on_grid(ci: Curve, cj: Curve, shifts: np.ndarray):
    """Per shift d: the sum of squared scaled residuals of both directions and the number of
    points of ci and of cj inside the other's range (vectorised over the shifts)."""
    s = math.hypot(ci.sigma, cj.sigma)

    def side(a, b, moved):
        u = a.x[None, :] - moved[:, None]
        inside = (u >= b.x[0]) & (u <= b.x[-1])
        res = np.where(inside, a.y[None, :] - b.spline(np.clip(u, b.x[0], b.x[-1])), 0.0)
        return np.sum(res**2, axis=1) / s**2, np.count_nonzero(inside, axis=1)

    ss_i, n_i = side(ci, cj, shifts)
    ss_j, n_j = side(cj, ci, -shifts)
    return ss_i + ss_j, n_i, n_j


def shift_range(ci: Curve, cj: Curve) -> tuple[float, float]:
    """The shifts d at which ci and cj can overlap at all."""
    return ci.x[0] - cj.x[-1], ci.x[-1] - cj.x[0]


def scan_pair(ci: Curve, cj: Curve, min_points: int, step: float, source: str) -> float:
    """Shift d with the smallest mean squared residual on a grid (vectorised over the grid)."""
    lo, hi = shift_range(ci, cj)
    grid = np.arange(lo, hi + 0.5 * step, step)
    ss, n_i, n_j = mismatch_on_grid(ci, cj, grid)
    ok = (n_i >= min_points) & (n_j >= min_points)
    if not np.any(ok):
        raise InputError(
            source,
            f"segments {ci.label!r} ({ci.temperature:.2f} degC) and {cj.label!r} "
            f"({cj.temperature:.2f} degC) overlap by fewer than {min_points} points of each at "
            "every shift: horizontal shifting between them is impossible",
        )
    objective = np.where(ok, ss / np.maximum(n_i + n_j, 1), np.inf)
    return float(grid[np.argmin(objective)])


def pair_profile(
    ci: Curve, cj: Curve, d: float, *, min_points: int, step: float, sigma: float, noise_scale2=None
):
    """The profile interval of the pair's shift d
    (:func:`smpvisco.identification.shift.pair_profile.profile_interval`; ``sigma`` the
    fit's standard error, ``noise_scale2`` the factor on the noise variance of its
    noise-consistency test)."""

    def mismatch(shifts):
        ss, n_i, n_j = mismatch_on_grid(ci, cj, shifts)
        return ss, n_i + n_j, (n_i >= min_points) & (n_j >= min_points)

    return profile_interval(
        mismatch,
        shift_range(ci, cj),
        d,
        step=step,
        curvature_sigma=sigma,
        noise_scale2=noise_scale2,
    )


def fit_pair(ci: Curve, cj: Curve, d: float, step: float):
    """Solve w . r(d) = 0 by Newton on a fixed overlap set, repeated until the set is stable."""
    return solve_on_overlap(
        lambda d_: overlap_masks(ci, cj, d_),
        lambda d_, m: pair_eval(ci, cj, d_, m, weight_slope=True),
        d,
        step,
    )
