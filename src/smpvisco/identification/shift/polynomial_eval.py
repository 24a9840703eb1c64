"""A light evaluator of a numpy polynomial for the frequency shift's inner loop.

The pair mismatch of the frequency shift evaluates each sweep's smooth-polynomial slope
about two thousand times per identification, on a handful of points each time, and
``numpy.polynomial.Polynomial.__call__`` spends most of such a call on argument handling.
:class:`PolynomialEvaluator` takes the polynomial's window map and coefficients and repeats
its arithmetic in the same order (z = off + scl x, then Horner from the highest
coefficient), on Python floats for a handful of points and on arrays otherwise (both are
IEEE double operations), so its values are the same floating-point numbers
(tests/test_polynomial_eval.py compares them bit for bit).
"""

from __future__ import annotations

import numpy as np

# Up to this many points the polynomial is evaluated on Python floats (the same IEEE
# operations in the same order, without numpy's per-call cost on a handful of points).
_SMALL = 16


class PolynomialEvaluator:
    """A ``numpy.polynomial.Polynomial``, evaluated with less overhead per call."""

    def __init__(self, polynomial):
        self.offset, self.scale = polynomial.mapparms()
        self.coef = np.asarray(polynomial.coef, dtype=float)
        self._floats = (float(self.offset), float(self.scale), self.coef[::-1].tolist())

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        if x.size <= _SMALL:
            return np.array([self._at(xi) for xi in x.ravel().tolist()]).reshape(x.shape)
        z = self.offset + self.scale * x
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

    def _at(self, x: float) -> float:
        offset, scale, descending = self._floats
        z = offset + scale * x
        value = descending[0]
        for c in descending[1:]:
            value = c + value * z
        return value
