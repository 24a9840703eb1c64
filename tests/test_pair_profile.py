"""The profile interval of a pair's shift (smpvisco.identification.shift.pair_profile) on
cases with known answers: a mismatch exactly quadratic in the shift (half-width 1 /
sqrt(J^T J)), a pair of curves with a sharp feature (half-width = the analytic curvature
sigma times the pair's Birge factor; the chain's std left as the fit gives it) and pairs
on a flat plateau (an interval that covers the true shift, wide, flagged and carried into
the chain's std)."""

import math

import numpy as np
import pandas as pd

from smpvisco.identification.shift.curves import curves_from_frame, fit_pair, pair_profile
from smpvisco.identification.shift.pair_profile import profile_interval
from smpvisco.identification.shift.time_domain import shift_segments
from smpvisco.reporting.reliability_lines import reliability_lines


def _frame(curve, shifts, *, noise=0.0, seed=0, x_range=(1.0, 3.0), ppd=20):
    """Segments 1..n at 10, 20, .. degC with log10 E = curve(log10 t - log10 a_k)."""
    rng = np.random.default_rng(seed)
    x = np.linspace(*x_range, int(round(ppd * (x_range[1] - x_range[0]))) + 1)
    rows = []
    for k, a in enumerate(shifts):
        y = curve(x - a) + noise * rng.standard_normal(x.size)
        rows.append(
            pd.DataFrame(
                {
                    "segment": k + 1,
                    "temperature_C": 10.0 * (k + 1),
                    "time_s": 10.0**x,
                    "modulus_MPa": 10.0**y,
                }
            )
        )
    return pd.concat(rows, ignore_index=True)


def test_quadratic_mismatch_gives_the_curvature_sigma_exactly():
    # r_k(d) = e_k + J_k (d - d0): delta(d) = (d - d0)^2 J^T J / birge^2; the residual count
    # does not change with d here
    # + e_k, e orthogonal to J with e^T e = 2.25 (n - 1): the minimum stays at d0, the
    # pair's Birge factor is 1.5, and the level is crossed at d0 +- 1.5 / sqrt(J^T J)
    rng = np.random.default_rng(3)
    J, e = rng.normal(size=40), rng.normal(size=40)
    e -= (e @ J) / (J @ J) * J
    e *= math.sqrt(2.25 * (J.size - 1) / (e @ e))
    d0, sigma = 0.37, 1.5 / math.sqrt(J @ J)

    def mismatch(shifts):
        ss = (e[None, :] + (shifts[:, None] - d0) * J[None, :]) ** 2
        return ss.sum(axis=1), np.full(shifts.size, J.size), np.ones(shifts.size, bool)

    p = profile_interval(mismatch, (-3.0, 3.0), d0, step=0.01, curvature_sigma=sigma)
    # brentq's xtol is 1e-6 of a grid step: the ends are exact to far better than 1e-6
    assert abs(p.lo - (d0 - sigma)) < 1e-6 and abs(p.hi - (d0 + sigma)) < 1e-6
    assert abs(p.half_width - sigma) < 1e-6
    assert not p.flat and abs(p.birge_factor - 1.5) < 1e-9


def _sharp(u):
    return 2.0 - 1.5 * np.tanh(u / 0.4)


def test_sharp_pair_profile_matches_the_analytic_curvature_sigma():
    # the noise level given (the true one): J^T J = sum F'(u)^2 / s^2 over the overlapping
    # points of both directions, F' the analytic slope; half-width = birge / sqrt(J^T J)
    # d = 0.525 puts the other curve's ends half a point spacing (0.025 decades) from every
    # point: no point enters or leaves the overlap within several sigma (~0.001)
    shifts, s_point = (0.0, -0.525), 0.01
    frame = _frame(_sharp, shifts, noise=s_point, seed=4, x_range=(-1.0, 1.5))
    ci, cj = curves_from_frame(frame, "test", {1: s_point, 2: s_point})
    d_true = shifts[0] - shifts[1]
    d_hat, _ = fit_pair(ci, cj, d_true, 0.01)
    s = math.hypot(s_point, s_point)

    def slope(u):
        return -1.5 / 0.4 / np.cosh(u / 0.4) ** 2

    ui, uj = ci.x - d_hat, cj.x + d_hat
    inside_i = (ui >= cj.x[0]) & (ui <= cj.x[-1])
    inside_j = (uj >= ci.x[0]) & (uj <= ci.x[-1])
    jtj = np.sum(slope(ui[inside_i] - shifts[1]) ** 2) + np.sum(
        slope(uj[inside_j] - shifts[0]) ** 2
    )
    sigma = s / math.sqrt(jtj)
    p = pair_profile(ci, cj, d_hat, min_points=2, step=0.01, sigma=sigma)
    # the residuals' variance is about 1 (0.5..1: the other curve's interpolant averages its
    # points' noise), so the Birge factor is near 1, within the spread of a chi^2 of ~100
    assert 0.5 < p.birge_factor < 1.3, p
    # 3 %: the spline's slope differs from the analytic F' by the noise (sigma / h ~ 0.2 of
    # ~3) averaged over ~80 points, and the residual is linear in d to O(sigma F''/F')
    assert abs(p.half_width / (p.birge_factor * sigma) - 1.0) < 0.03, (p, sigma)
    assert not p.flat


def test_noisy_sharp_pairs_keep_the_fit_sigma():
    # a relaxation over the segments' window: each pair's profile lies within its sandwich
    # sigma, so nothing is added and no pair is flagged
    shifts = (1.0, 0.5, 0.0, -0.5)
    result = shift_segments(
        _frame(_sharp, shifts, noise=0.003, seed=1, x_range=(-1.0, 1.5)), 30.0, refine=False
    )
    for entry in result.diagnostics["pairwise"]:
        assert not entry["flat_overlap"]
        assert entry["log10_shift_std"] == entry["log10_shift_curvature_std"]
    assert result.metrics()["flat_overlap_pairs"] == []


def _plateau_then_transition(u):
    # a rubbery plateau with a slope of 1e-3 per decade for u > 2, a transition below
    return 0.3 - 1e-3 * u + 1.2 * (1.0 - np.tanh((u + 1.0) / 0.5)) / 2.0


def test_flat_plateau_pair_is_wide_covers_the_truth_and_is_flagged():
    shifts = (0.0, -0.8)
    frame = _frame(_plateau_then_transition, shifts, noise=0.004, seed=2, x_range=(3.0, 6.0))
    ci, cj = curves_from_frame(frame, "test", None)
    d_true = shifts[0] - shifts[1]
    result = shift_segments(
        _frame(_plateau_then_transition, (3.0, 2.2, 1.4, 0.0, -0.8), noise=0.004, seed=2),
        30.0,
        refine=False,
    )
    d_fit = float(result.diagnostics["pairwise"][-1]["log10_shift"])
    p = pair_profile(ci, cj, d_fit, min_points=2, step=0.01, sigma=0.01)
    assert p.lo <= d_true <= p.hi
    assert p.half_width > 0.5 and p.flat, p
    # through the chain: the hot pair on the plateau flagged and its std the profile's
    # (segment 4 reaches the transition only by 0.5 decade: 3/4 is flat too, fitted 0.36
    # decades from the truth on 5 points of each with a curvature sigma of 0.035)
    flat = result.metrics()["flat_overlap_pairs"]
    assert flat == ["3/4", "4/5"], flat
    for pair in result.diagnostics["pairwise"][-2:]:
        assert (
            pair["log10_shift_std"] >= pair["profile_sigma"] > 5 * pair["log10_shift_curvature_std"]
        )
        assert pair["profile_lo"] <= pair["log10_shift"] <= pair["profile_hi"]
    f = result.factors
    error = f["log10_aT"].to_numpy() - (np.array([3.0, 2.2, 1.4, 0.0, -0.8]) - 1.4)
    assert np.all(np.abs(error) <= 2.0 * f["log10_aT_std"].to_numpy() + 1e-12), error
    lines = reliability_lines({"mastercurve": result.metrics()})
    assert any("4/5" in line and "flat" in line for line in lines)
