"""A light evaluator of a numpy polynomial for the frequency shift's inner loop.

The pair mismatch of the frequency shift evaluates each sweep's smooth-polynomial slope
about two thousand times per identification, on a handful of points each time, and
``numpy.polynomial.Polynomial.__call__`` spends most of such a call on argument handling.
:class:`PolynomialEvaluator` takes the polynomial's window map and coefficients and repeats
its arithmetic in the same order (z = off + scl x, then Horner from the highest
coefficient), so its values are the same floating-point numbers
(tests/test_polynomial_eval.py compares them bit for bit).
"""

from __future__ import annotations

import numpy as np


class PolynomialEvaluator:
    """A ``numpy.polynomial.Polynomial``, evaluated with less overhead per call."""

    def __init__(self, polynomial):
        self.offset, self.scale = polynomial.mapparms()
        self.coef = np.asarray(polynomial.coef, dtype=float)

    def __call__(self, x):
        z = self.offset + self.scale * np.asarray(x, dtype=float)
        coef = self.coef
        if coef.size == 1:
            return np.full_like(z, coef[0])
        # Horner in place: c + v z and (v z) + c are the same rounded numbers
        value = z * coef[-1]
        value += coef[-2]
        for c in coef[-3::-1]:
            value *= z
            value += c
        return value
