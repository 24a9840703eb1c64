"""The frequency shift's light spline evaluator against scipy's CubicSpline, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from smpvisco.identification.shift import spline_eval
from smpvisco.identification.shift.spline_eval import SplineEvaluator


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("nu", [0, 1])
def test_values_and_slopes_are_scipys_to_the_last_bit(seed, nu):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(-4.0, 2.0, 12))
    spline = CubicSpline(x, rng.normal(size=x.size))
    u = np.concatenate([x, rng.uniform(-6.0, 4.0, 40)])  # on the knots, between, beyond
    # equal floats, not close ones: a last-bit difference would reach the pair shifts'
    # Newton iterations and the shift factors
    np.testing.assert_array_equal(SplineEvaluator(spline)(u, nu), spline(u, nu))
    grid = u[None, :] - rng.uniform(-1.0, 1.0, 7)[:, None]  # the scans' (shifts, points)
    np.testing.assert_array_equal(SplineEvaluator(spline)(grid, nu), spline(grid, nu))
    assert SplineEvaluator(spline)(u[:0], nu).shape == (0,)


def test_vector_valued_basis_spline_is_scipys():
    x = np.linspace(-3.0, 1.0, 9)
    basis = CubicSpline(x, np.eye(x.size))  # the sweeps' interpolation weights
    u = np.linspace(-3.5, 1.5, 23)
    out = SplineEvaluator(basis)(u)
    assert out.shape == (u.size, x.size)
    np.testing.assert_array_equal(out, basis(u))


@pytest.mark.parametrize("seed", range(20))
def test_columns_of_one_joint_spline_are_the_separate_splines(seed):
    # the frequency shift builds one spline of E', E'' and the identity per sweep: each
    # column must be the spline of that column alone, to the last bit (values and slopes)
    rng = np.random.default_rng(seed)
    x = np.unique(rng.uniform(-4.0, 2.0, int(rng.integers(4, 30))))
    y = rng.normal(size=(2, x.size))
    joint = CubicSpline(x, np.column_stack([*y, np.eye(x.size)]))
    u = np.concatenate([x, rng.uniform(-6.0, 4.0, 40)])
    for nu in (0, 1):
        for c in range(2):
            alone = CubicSpline(x, y[c])
            np.testing.assert_array_equal(SplineEvaluator(joint, c)(u, nu), alone(u, nu))
        basis = CubicSpline(x, np.eye(x.size))
        np.testing.assert_array_equal(SplineEvaluator(joint, slice(2, None))(u, nu), basis(u, nu))


def test_columns_without_the_private_kernel(monkeypatch):
    monkeypatch.setattr(spline_eval, "_ppoly", None)
    x = np.linspace(0.0, 2.0, 7)
    joint = CubicSpline(x, np.column_stack([np.cos(x), np.eye(x.size)]))
    u = np.linspace(-0.5, 2.5, 11)
    np.testing.assert_array_equal(SplineEvaluator(joint, 0)(u, 1), CubicSpline(x, np.cos(x))(u, 1))
    basis = SplineEvaluator(joint, slice(1, None))(u)
    np.testing.assert_array_equal(basis, CubicSpline(x, np.eye(x.size))(u))


def test_periodic_or_other_axis_refused():
    x = np.linspace(0.0, 1.0, 6)
    with pytest.raises(ValueError):
        SplineEvaluator(CubicSpline(x, np.sin(2 * np.pi * x).round(12), bc_type="periodic"))
    with pytest.raises(ValueError):
        SplineEvaluator(CubicSpline(x, np.ones((3, x.size)), axis=1))


def test_the_pinned_scipy_has_the_private_kernel():
    # the fast path rests on scipy's private scipy.interpolate._ppoly.evaluate; a scipy
    # without it falls back to the spline's own call, correct but slower (the frequency
    # route's speed against pyvisco, benchmarks/bench_pyvisco.py): an upgrade of the pinned
    # scipy that drops it fails here instead of slowing down unnoticed
    assert spline_eval._ppoly is not None
    assert callable(spline_eval._ppoly.evaluate)


def test_without_the_private_kernel_the_spline_is_called(monkeypatch):
    monkeypatch.setattr(spline_eval, "_ppoly", None)
    x = np.linspace(0.0, 2.0, 7)
    spline = CubicSpline(x, np.cos(x))
    u = np.linspace(-0.5, 2.5, 11)
    np.testing.assert_array_equal(SplineEvaluator(spline)(u, 1), spline(u, 1))
