"""Grid scan of the shift between two frequency sweeps, vectorised over the grid.

The same objective as the per-shift loop of the frequency route: for each shift d on the
grid, the mean over both channels and both directions of the squared residuals
(y_a - f_b(x_a - d)) / s and (y_b - f_a(x_b + d)) / s on the overlapping points, s the
channel's combined noise; shifts with fewer than ``min_points`` points of either sweep in
the overlap are skipped, and the first grid point of the smallest mean wins. All shifts are
evaluated in one spline call per channel and direction, as the time-domain scan does.
"""

from __future__ import annotations

import math

import numpy as np


def _side(x, y, x_other, splines_other, shifts, scale):
    """Per-shift sum of squared scaled residuals of (x, y) against the other sweep's splines,
    and the number of points inside its range."""
    u = x[None, :] - shifts[:, None]
    inside = (u >= x_other[0]) & (u <= x_other[-1])
    # the splines only at the points inside (an elementwise evaluation: the same values),
    # zeros elsewhere, so each shift's row sums the same numbers in the same order
    points = u[inside]
    data = np.broadcast_to(y[:, None, :], (len(y), *u.shape))
    total = np.zeros(shifts.size)
    for c, spline in enumerate(splines_other):
        res = np.zeros(u.shape)
        res[inside] = (data[c][inside] - spline(points)) / scale[c]
        total += np.sum(res * res, axis=1)
    return total, np.count_nonzero(inside, axis=1)


def scan_shift(a, b, min_points: int, step: float):
    """The grid shift of smallest mean squared residual, or None if no shift overlaps enough.

    ``a`` and ``b`` carry ``x`` (increasing), ``y`` (channels x points), ``sigma`` (per
    channel) and ``splines`` (one per channel).
    """
    grid = np.arange(a.x[0] - b.x[-1], a.x[-1] - b.x[0] + 0.5 * step, step)
    scale = np.array([math.hypot(sa, sb) for sa, sb in zip(a.sigma, b.sigma, strict=True)])
    ss_a, n_a = _side(a.x, a.y, b.x, b.splines, grid, scale)
    ss_b, n_b = _side(b.x, b.y, a.x, a.splines, -grid, scale)
    ok = (n_a >= min_points) & (n_b >= min_points)
    if not np.any(ok):
        return None
    channels = len(a.splines)
    objective = np.where(ok, (ss_a + ss_b) / np.maximum(channels * (n_a + n_b), 1), np.inf)
    return float(grid[np.argmin(objective)])


def pair_mismatch(a, b, min_points: int, channels=None, inflation=None):
    """shifts -> (sum of squared scaled residuals, residual count, admissible) of the pair's
    objective on ``channels`` (default all), each channel's combined noise times
    sqrt(``inflation``) (default 1), as the pair's fit weighs them; admissible where each
    sweep has ``min_points`` points in the overlap."""
    channels = list(range(len(a.splines)) if channels is None else channels)
    scale = np.array(
        [
            math.hypot(a.sigma[c], b.sigma[c])
            * math.sqrt(1.0 if inflation is None else inflation[c])
            for c in channels
        ]
    )
    ya, yb = a.y[channels], b.y[channels]
    splines_a = [a.splines[c] for c in channels]
    splines_b = [b.splines[c] for c in channels]

    def mismatch(shifts):
        ss_a, n_a = _side(a.x, ya, b.x, splines_b, shifts, scale)
        ss_b, n_b = _side(b.x, yb, a.x, splines_a, -shifts, scale)
        ok = (n_a >= min_points) & (n_b >= min_points)
        return ss_a + ss_b, len(channels) * (n_a + n_b), ok

    return mismatch


def shift_range(a, b) -> tuple[float, float]:
    """The shifts at which sweeps a and b can overlap at all."""
    return a.x[0] - b.x[-1], a.x[-1] - b.x[0]
