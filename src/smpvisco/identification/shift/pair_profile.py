"""Profile interval of one pair's shift: how far the overlap mismatch lets the shift move.

The pair fit's standard error (the sandwich of :mod:`smpvisco.identification.shift.
time_domain`, "Uncertainty") is the curvature of the mismatch at its minimum. Where the
overlap is flat (both curves on a plateau) the minimum can be sharp locally, a few hundredths
of a decade, while the mismatch hardly rises over decades of shift: the curvature sigma
says nothing about where else the curves superpose as well.

The profile scans the mismatch over every shift d of the pair's admissible range (grid step
``step``) and keeps the shifts where

    delta(d) = (n_hat * msr(d) - chi2_min) / birge^2 <= 1,

the 1-dof chi-square level (68.3 %, one standard error): msr(d) is the mean squared scaled
residual over the points in the overlap at d (the number of points changes with d, so the
mismatch is compared per residual and scaled to the n_hat residuals of the minimum),
chi2_min = n_hat * msr at its minimum next to the fitted shift d_hat (the fit solves the
smoothed estimating equation, so the two differ by a few grid steps at most; the minimum is
located on a finer grid and refined by a parabola), and birge^2 = chi2_min
/ (n_hat - 1), the pair's reduced chi^2, scales the noise to the misfit found, up or down,
as the chain's chi2_red scales the sandwich (scaled only up, a noise level that the
segments' smooth models overestimate would widen the profile of every sharp pair beyond
its sandwich sigma). Only shifts whose overlap keeps at least half of the minimum's
residuals (``MIN_OVERLAP_FRACTION``) and ``min_points`` of each curve enter.

The interval is the connected run of accepted shifts around the minimum (and d_hat), its
ends refined between grid points by linear interpolation of delta(d) on a finer grid; its
half-width is the profile sigma. For a mismatch quadratic in d, delta = (d - d_min)^2 J^T J
/ birge^2 and the half-width is birge / sqrt(J^T J), the curvature sigma scaled by the
pair's Birge factor (tests/test_pair_profile.py).

Flat overlaps.  The profile compares shifts with the minimum's mismatch, and on a plateau
that minimum is often a small overlap whose few residuals are small by chance (the virtual
kinked specimen's 125/130 degC pair: 5 residuals, 1.8 decades from the truth, where the
full overlap superposes as well within the noise). So each shift is also tested on its own:
it superposes within the noise when its sum of squared residuals, over the noise variance
scaled by the larger of birge^2 and ``noise_scale2`` (the time domain's chain chi2_red: a
noise level the smooth models overestimate would make every pair look flat; by default 1),
is at most the ``NOISE_LEVEL`` quantile of chi^2 with as many degrees of
freedom as it has residuals (a goodness-of-fit test, whose accepted set covers the true
shift with that probability whatever the overlap). If that set reaches farther from d_hat
than ``FLAT_RATIO`` standard errors, the pair is flagged ``flat`` and its interval spans the
whole set: the shift is fixed only to within the range over which the curves superpose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2 as chi2_distribution

# Shifts whose overlap holds fewer than this fraction of the minimum's residuals are not
# compared (a mean over a handful of residuals is small by chance).
MIN_OVERLAP_FRACTION = 0.5
# Shifts that superpose within the noise this many standard errors (the larger of the
# profile's and the curvature's) away from the fitted one make the pair flat: for a sharp
# minimum the noise-consistent set reaches about (2 n)^(1/4) standard errors (n residuals,
# 3-4 for the 50-100 of a pair), so 10 flags only a mismatch that stays flat far beyond.
FLAT_RATIO = 10.0
# How far (grid steps) from the fitted shift the mismatch's own minimum is looked for, and
# how much finer than the scan's grid the minimum and the interval's ends are resolved.
LOCAL_MINIMUM_STEPS = 5
FINE = 8
# The quantile of chi^2 below which an overlap counts as superposing within the noise: the
# one-standard-error probability of the profile's own 1-dof level.
NOISE_LEVEL = 0.6827


@dataclass(frozen=True)
class PairProfile:
    """The profile interval [lo, hi] of a pair's shift (decades) and why it was flagged."""

    lo: float
    hi: float
    birge_factor: float
    flat: bool
    reason: str  # "" when not flat

    @property
    def half_width(self) -> float:
        return 0.5 * (self.hi - self.lo)

    def record(self) -> dict:
        return {
            "profile_lo": float(self.lo),
            "profile_hi": float(self.hi),
            "profile_sigma": float(self.half_width),
            "profile_birge_factor": float(self.birge_factor),
            "flat_overlap": bool(self.flat),
            "flat_overlap_reason": self.reason,
        }


def profile_interval(
    mismatch, bounds, d_hat: float, *, step: float, curvature_sigma: float, noise_scale2=None
):
    """The profile interval of a pair's shift (module docstring).

    Parameters
    ----------
    mismatch : callable
        shifts (array) -> (sum of squared scaled residuals, residual count, admissible) per
        shift, ``admissible`` true where each curve has its minimum points in the overlap.
    bounds : (float, float)
        The range of shifts to scan (where the curves can overlap at all).
    d_hat : float
        The fitted shift.
    step : float
        Grid step of the scan (decades).
    curvature_sigma : float
        The fit's own standard error of the shift (for the ``FLAT_RATIO`` test).
    noise_scale2 : float, optional
        The factor on the noise variance of the noise-consistency test (module docstring,
        "Flat overlaps"); default max(1, the pair's reduced chi^2).

    Returns
    -------
    PairProfile
    """
    n_hat = float(mismatch(np.array([d_hat]))[1][0])

    def chi2(d):
        ss, n, ok = mismatch(np.atleast_1d(np.asarray(d, dtype=float)))
        return n_hat * ss / np.maximum(n, 1), ok & (n >= MIN_OVERLAP_FRACTION * n_hat)

    d_min, chi2_min = _local_minimum(chi2, d_hat, step)
    birge2 = max(chi2_min / max(n_hat - 1.0, 1.0), 1e-300)
    grid = np.union1d(np.arange(bounds[0], bounds[1] + 0.5 * step, step), [d_hat, d_min])

    def delta(d):
        value, usable = chi2(d)
        return np.where(usable, (value - chi2_min) / birge2, np.inf), usable

    ss, n, ok = mismatch(grid)  # once: the profile and the noise test share it
    values = np.where(
        ok & (n >= MIN_OVERLAP_FRACTION * n_hat),
        (n_hat * ss / np.maximum(n, 1) - chi2_min) / birge2,
        np.inf,
    )
    centre = int(np.searchsorted(grid, d_min))
    accepted = values <= 1.0
    accepted[centre] = True
    left, right = centre, centre
    while left > 0 and accepted[left - 1]:
        left -= 1
    while right < grid.size - 1 and accepted[right + 1]:
        right += 1
    # the interval holds the fitted shift too
    lo = min(_crossing(delta, grid, left, -1), d_hat)
    hi = max(_crossing(delta, grid, right, +1), d_hat)
    noise2 = max(birge2, 1.0) if noise_scale2 is None else max(birge2, float(noise_scale2))
    noise_lo, noise_hi = _within_noise((ss, n, ok), grid, d_hat, noise2)
    reach = max(d_hat - noise_lo, noise_hi - d_hat)
    # a fit without a finite sigma (no slope in the overlap) is judged on its profile alone
    scale = max(0.5 * (hi - lo), curvature_sigma if np.isfinite(curvature_sigma) else 0.0)
    if reach > FLAT_RATIO * scale:
        reason = (
            f"the mismatch stays within the noise from {noise_lo - d_hat:+.2f} to "
            f"{noise_hi - d_hat:+.2f} decades of the fitted shift"
        )
        lo, hi = min(lo, noise_lo), max(hi, noise_hi)
        return PairProfile(float(lo), float(hi), float(np.sqrt(birge2)), True, reason)
    return PairProfile(float(lo), float(hi), float(np.sqrt(birge2)), False, "")


def _local_minimum(chi2, d_hat: float, step: float) -> tuple[float, float]:
    """The mismatch's own minimum next to the fitted shift: the fit solves the smoothed
    estimating equation, not the least-squares condition, so the two differ (by up to
    ``LOCAL_MINIMUM_STEPS`` grid steps); found on a grid ``FINE`` times finer and refined by
    the parabola through its neighbours. d_hat itself where nothing lower is found."""
    fine = np.arange(-FINE * LOCAL_MINIMUM_STEPS, FINE * LOCAL_MINIMUM_STEPS + 1)
    near = d_hat + (step / FINE) * fine
    value, usable = chi2(near)
    d_min, chi2_min = d_hat, float(chi2(d_hat)[0][0])
    value = np.where(usable, value, np.inf)
    best = int(np.argmin(value))
    if 0 < best < near.size - 1 and np.all(np.isfinite(value[best - 1 : best + 2])):
        d_vertex, chi2_vertex = _vertex(near[best - 1 : best + 2], value[best - 1 : best + 2])
        if chi2_vertex < chi2_min:
            d_min, chi2_min = d_vertex, chi2_vertex
    return d_min, chi2_min


def _within_noise(scan, grid, d_hat: float, noise2: float) -> tuple[float, float]:
    """The smallest and largest admissible shift of ``grid`` whose overlap superposes within
    the noise: sum of squared residuals / noise2 at most the ``NOISE_LEVEL`` quantile of
    chi^2 with as many degrees of freedom as residuals (d_hat itself always qualifies).
    ``scan``: the mismatch on the grid (sums, counts, admissible)."""
    ss, n, ok = scan
    # the quantile once per distinct count: the grid's thousands of shifts share a few dozen
    counts, where = np.unique(np.maximum(n, 1), return_inverse=True)
    quantile = chi2_distribution.ppf(NOISE_LEVEL, counts)[where]
    within = ok & (ss / noise2 <= quantile)
    shifts = np.append(grid[within], d_hat)
    return float(shifts.min()), float(shifts.max())


def _crossing(delta, grid, end: int, direction: int) -> float:
    """Where delta first exceeds 1 between grid[end] (accepted) and its outer neighbour, by
    linear interpolation on a grid ``FINE`` x 8 times finer; grid[end] itself when that
    neighbour is outside the grid or not usable."""
    outer = end + direction
    if outer < 0 or outer >= grid.size:
        return float(grid[end])
    shifts = np.linspace(grid[end], grid[outer], 8 * FINE + 1)
    values, usable = delta(shifts)
    if not usable[-1]:
        return float(grid[end])
    above = np.flatnonzero(values > 1.0)
    if above.size == 0 or above[0] == 0:
        return float(grid[end])
    k = int(above[0])
    v0, v1 = values[k - 1], values[k]
    weight = (1.0 - v0) / (v1 - v0) if np.isfinite(v1) and v1 > v0 else 0.0
    return float(shifts[k - 1] + weight * (shifts[k] - shifts[k - 1]))


def _vertex(x, y) -> tuple[float, float]:
    """The vertex of the parabola through three equally spaced points (the middle one
    lowest)."""
    h = x[1] - x[0]
    curvature = y[0] - 2.0 * y[1] + y[2]
    if not curvature > 0:
        return float(x[1]), float(y[1])
    offset = 0.5 * h * (y[0] - y[2]) / curvature
    return float(x[1] + offset), float(y[1] - 0.125 * (y[0] - y[2]) ** 2 / curvature)


def profiled_covariance(cov_d: np.ndarray, profiles):
    """The pairs' covariance with each pair's variance raised to its profile's half-width^2,
    and the variance added per pair. A pair without a finite variance (no slope in its
    overlap) takes the profile's as its whole variance, uncorrelated with the others."""
    cov = np.array(cov_d, dtype=float)
    half = np.array([p.half_width for p in profiles], dtype=float)
    var = np.diag(cov).copy()
    broken = ~np.isfinite(var)
    cov[broken, :], cov[:, broken] = 0.0, 0.0
    extra = np.where(broken, half**2, np.clip(half**2 - np.where(broken, 0.0, var), 0.0, None))
    return cov + np.diag(extra), extra


def flat_pair_names(info: list[dict]) -> list[str]:
    """``cold/hot`` labels of the pairs whose profile was flagged flat."""
    return [f"{e['cold_segment']}/{e['hot_segment']}" for e in info if e.get("flat_overlap")]
