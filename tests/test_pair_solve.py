"""The pair solve of the shift chain (smpvisco.identification.shift.pairs.solve_on_overlap)
ends on a root of g(d) = w(d) . r(d), or says it did not.

The analytic pairs: two residuals r(d) = (1, d - c) with dr/dd = (0, 1) and weights
w(d) = (q(d) - (d - c), 1), so g(d) = q(d) whatever c is, while the Gauss-Newton slope,
w . dr/dd = 1, leaves out dw/dd . r.  With q(d) = (1 - m) e + e^3 / 4, e = d - d_root,
the true slope at the root is 1 - m: each Gauss-Newton step multiplies the error by
about m, so m < -1 oscillates outwards, -1 < m < 0 oscillates inwards (slowly near -1)
and 0 < m < 1 closes in monotonically.  Given dw/dd (the evaluation's fifth entry, as
the shift routes give it), the solve takes the exact slope g'(d) and Newton closes in
quadratically.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from smpvisco.identification.shift import frequency
from smpvisco.identification.shift.pairs import PairSolveWarning, PairTerms, solve_on_overlap

ROOT = Path(__file__).resolve().parents[1]
D_ROOT, C = 0.7318, -0.25
MASKS = (np.ones(2, dtype=bool),)


def _analytic_pair(q, dq=None):
    """(overlap, evaluate) of the analytic pair with g(d) = q(d); with ``dq`` (q'), the
    evaluation gives dw/dd too."""

    def evaluate(d, masks):
        r = np.array([1.0, d - C])
        jac = np.array([0.0, 1.0])
        smooth = np.array([q(d) - (d - C), 1.0])
        if dq is None:
            return PairTerms(r, jac, smooth)
        return PairTerms(r, jac, smooth, None, np.array([dq(d) - 1.0, 0.0]))

    return (lambda d: MASKS), evaluate


def _cubic(m):
    def q(d):
        e = d - D_ROOT
        return (1.0 - m) * e + 0.25 * e**3

    return q


def _cubic_slope(m):
    def dq(d):
        return (1.0 - m) + 0.75 * (d - D_ROOT) ** 2

    return dq


def _old_solve(overlap, evaluate, d, step):
    """The solve before the safeguard (plain Newton, 50 steps per overlap), verbatim, and
    whether its Newton walks ended on the step tolerance."""
    masks, converged = overlap(d), True
    for _ in range(10):
        for _ in range(50):
            r, jac, smooth = evaluate(d, masks)[:3]
            slope = float(smooth @ jac)
            if not slope > 0:
                converged = False
                break
            delta = float(np.clip(-(smooth @ r) / slope, -step, step))
            d += delta
            if abs(delta) < 1e-13:
                converged = True
                break
        else:
            converged = False
        new = overlap(d)
        if all(np.array_equal(a, b) for a, b in zip(new, masks, strict=True)):
            break
        masks = new
    return d, masks, converged


@pytest.mark.parametrize("m", [-1.5, -3.0, -0.97])
def test_a_walk_that_oscillates_ends_on_the_root(m):
    # m = -1.5 and -3 oscillate outwards (to the step clip), -0.97 inwards too slowly to
    # meet the tolerance in 50 steps (0.97^50 = 0.22): Brent's method between two iterates
    # of opposite g, to 1e-12 decades, so 1e-10 holds with a hundredfold margin.
    overlap, evaluate = _analytic_pair(_cubic(m))
    with warnings.catch_warnings():
        warnings.simplefilter("error", PairSolveWarning)  # a root: no warning
        solve = solve_on_overlap(overlap, evaluate, D_ROOT + 0.08, 0.1)
    assert solve.converged and solve.how == "bracketed"
    assert abs(solve.d - D_ROOT) < 1e-10
    old_d, _, old_converged = _old_solve(overlap, evaluate, D_ROOT + 0.08, 0.1)
    assert not old_converged and abs(old_d - D_ROOT) > 1e-3  # the old walk is no root


@pytest.mark.parametrize("m", [0.3, -0.4, 0.0, -0.55])
def test_a_walk_that_converges_gives_the_old_bits(m):
    overlap, evaluate = _analytic_pair(_cubic(m))
    for start in (D_ROOT + 0.35, D_ROOT - 0.02):
        old_d, old_masks, old_converged = _old_solve(overlap, evaluate, start, 0.1)
        assert old_converged
        solve = solve_on_overlap(overlap, evaluate, start, 0.1)
        assert solve.converged and solve.how == "newton"
        assert solve.d == old_d  # the same floating-point number, not merely close
        d, masks = solve  # unpacks as the callers read it
        assert d == old_d and masks is old_masks


@pytest.mark.parametrize("m", [-1.5, -3.0, -0.97, 0.3, -0.4])
def test_with_the_weights_slope_newton_closes_in_quadratically(m):
    # the walks that oscillate with the Gauss-Newton slope (m <= -0.97) and those that
    # close in linearly: with g'(d) exact, Newton from 0.08 decades off reaches the step
    # tolerance (1e-13) in a handful of steps (quadratic: 0.08 -> ~1e-2 -> ~1e-4 -> ~1e-8
    # -> ~1e-16 for |q''/2q'| <= 1.2 here; 8 evaluations leave room for the clip and the
    # final step), on the root to 1e-12 (the last step is below 1e-13)
    calls = []
    overlap, evaluate = _analytic_pair(_cubic(m), _cubic_slope(m))

    def counted(d, masks):
        calls.append(d)
        return evaluate(d, masks)

    with warnings.catch_warnings():
        warnings.simplefilter("error", PairSolveWarning)
        solve = solve_on_overlap(overlap, counted, D_ROOT + 0.08, 0.1)
    assert solve.converged and solve.how == "newton"
    assert abs(solve.d - D_ROOT) < 1e-12
    assert len(calls) <= 8


@pytest.mark.parametrize("m", [-1.5, -3.0])
def test_a_walk_bracketed_with_five_entries_ends_on_the_root(m):
    # dw/dd given as 0 (the evaluation's fifth entry): Newton's slope is then the
    # Gauss-Newton one, the walk oscillates outwards as in the four-entry test above, and
    # Brent's method, which evaluates g through the same five-entry evaluation, brackets it
    overlap, evaluate = _analytic_pair(_cubic(m), lambda d: 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PairSolveWarning)
        solve = solve_on_overlap(overlap, evaluate, D_ROOT + 0.08, 0.1)
    assert solve.converged and solve.how == "bracketed"
    assert abs(solve.d - D_ROOT) < 1e-10


def test_without_a_sign_change_the_best_iterate_is_flagged():
    # g(d) = (d - d0)^2 + 1 >= 1 has no root; the walk steps down by the clip (0.1) from
    # d0 + 1 through d0, so the iterate of smallest |g| lies within half a step of d0.
    d0 = 0.4

    overlap, evaluate = _analytic_pair(lambda d: (d - d0) ** 2 + 1.0)
    with pytest.warns(PairSolveWarning, match="best iterate"):
        solve = solve_on_overlap(overlap, evaluate, d0 + 1.0, 0.1)
    assert not solve.converged and solve.how == "best iterate"
    assert abs(solve.d - d0) < 0.05


def test_every_pair_solve_on_the_eplexor_sweeps_is_a_root_or_the_old_newton(monkeypatch):
    """pyvisco's Eplexor sweeps (tests/config.pyvisco_eplexor.yaml): each solve of the
    frequency route (Newton on the exact slope) ends on a root of g by Newton, and the
    Gauss-Newton walk of the old code from the same start, where it converged, ended on
    the same shift to 1e-11 decades (both stop on a step below 1e-13, the linear walk
    with its error up to m / (1 - m) ~ 1.4 times that step for m <= 0.58); where it did
    not (oscillating on E'' alone), the new solve is a root all the same."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_identification import _ingest, load_config

    from smpvisco.identification.shift.by_format import shift_by_format

    outcomes = []

    def both(overlap, evaluate, d, step):
        old_d, _, old_converged = _old_solve(overlap, evaluate, d, step)
        solve = solve_on_overlap(overlap, evaluate, d, step)
        # a root lies within 1e-9 decades of a bracketed shift: g changes sign across it
        g = [
            float(w @ r)
            for r, _, w, *_ in (evaluate(solve.d + h, solve.masks) for h in (-1e-9, 1e-9))
        ]
        outcomes.append((old_converged, old_d, solve, g[0] * g[1] <= 0.0))
        return solve

    monkeypatch.setattr(frequency, "solve_on_overlap", both)
    cfg = load_config(ROOT / "tests" / "config.pyvisco_eplexor.yaml")
    with warnings.catch_warnings():
        warnings.simplefilter("error", PairSolveWarning)  # every solve ends on a root
        shift_by_format(_ingest(cfg), "frequency", cfg["mastercurve"])
    assert all(s.converged and s.how == "newton" and root for _, _, s, root in outcomes)
    assert any(not ok for ok, *_ in outcomes)  # the old walk stalled on some pairs
    assert max(abs(s.d - d) for ok, d, s, _ in outcomes if ok) < 1e-11
