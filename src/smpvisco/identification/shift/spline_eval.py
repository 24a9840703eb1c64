"""A light evaluator of a scipy cubic spline for the frequency shift's inner loops.

The pair solves and scans of the frequency shift evaluate each sweep's not-a-knot splines
thousands of times per identification, on a few points each time, and ``PPoly.__call__``
spends most of such a call on argument handling. :class:`SplineEvaluator` hands the same
coefficients, breakpoints and points to the compiled kernel that ``__call__`` ends in
(``scipy.interpolate._ppoly.evaluate``), so its values are the same floating-point numbers
(tests/test_spline_eval.py compares them bit for bit).
"""

from __future__ import annotations

import numpy as np

try:
    from scipy.interpolate import _ppoly
except ImportError:  # a scipy without the private kernel: the spline's own call
    _ppoly = None


class SplineEvaluator:
    """A ``scipy.interpolate.CubicSpline`` (any ``PPoly`` on axis 0), evaluated with less
    overhead per call; ``nu`` is the derivative order, as for the spline.

    ``columns`` (an index or a slice of a vector-valued spline's values): only those are
    evaluated. Each column of a vector-valued spline has the coefficients of its own scalar
    spline (scipy solves the one tridiagonal system for every right-hand side; bit for bit,
    tests/test_spline_eval.py), so one spline of several curves on the same abscissae is
    built once and evaluated per curve."""

    def __init__(self, spline, columns=None):
        if spline.axis != 0 or spline.extrapolate == "periodic":
            raise ValueError("only splines along axis 0 without periodic extrapolation")
        self._spline = spline
        self._columns = columns
        c = spline.c if columns is None else spline.c[:, :, columns]
        c = np.ascontiguousarray(c)
        self._trailing = c.shape[2:]
        self._c = c.reshape(c.shape[0], c.shape[1], -1)
        self._x = np.ascontiguousarray(spline.x, dtype=float)
        self._extrapolate = bool(spline.extrapolate)

    def __call__(self, x, nu=0):
        if _ppoly is None:
            values = self._spline(x, nu)
            return values if self._columns is None else values[..., self._columns]
        x = np.asarray(x, dtype=float)
        flat = np.ascontiguousarray(x.ravel())
        out = np.empty((flat.size, self._c.shape[2]), dtype=self._c.dtype)
        _ppoly.evaluate(self._c, self._x, flat, nu, self._extrapolate, out)
        return out.reshape(x.shape + self._trailing)
