"""The frequency shift's light polynomial evaluator against numpy's Polynomial, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from smpvisco.identification.shift.polynomial_eval import PolynomialEvaluator
from smpvisco.identification.sweep_noise import smooth_polynomial


@pytest.mark.parametrize("seed", range(5))
def test_values_are_numpys_to_the_last_bit(seed):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(-4.0, 2.0, 10))
    polynomial = smooth_polynomial(x, rng.normal(size=x.size)).deriv()
    u = np.concatenate([x, rng.uniform(-6.0, 4.0, 40)])  # inside and beyond the window
    # the same operations in the same order: equal floats, not close ones (a last-bit
    # difference would reach the Newton iterations of the pair shifts)
    np.testing.assert_array_equal(PolynomialEvaluator(polynomial)(u), polynomial(u))
    assert PolynomialEvaluator(polynomial)(u[:0]).shape == (0,)


@pytest.mark.parametrize("degree", range(6))
def test_every_degree_is_numpys_to_the_last_bit(degree):
    rng = np.random.default_rng(degree)
    polynomial = np.polynomial.Polynomial(rng.normal(size=degree + 1), domain=[-4.0, 2.0])
    u = rng.uniform(-6.0, 4.0, 50)
    np.testing.assert_array_equal(PolynomialEvaluator(polynomial)(u), polynomial(u))
    for size in (1, 4, 16, 17):  # Python floats up to 16 points, arrays beyond
        np.testing.assert_array_equal(
            PolynomialEvaluator(polynomial)(u[:size]), polynomial(u[:size])
        )
    grid = u[:40].reshape(5, 8)
    np.testing.assert_array_equal(PolynomialEvaluator(polynomial)(grid), polynomial(grid))
