"""The table route: log10 a(T) of any law as a cubic-Hermite table, with its stated error.

Nodes over the data's temperature range widened by ``margin`` degC each side; at each node
the value log10 a(T_k) and the slope d log10 a / dT (the law's own ``dlog10a_dT`` where it
has one, else a central difference of step 1e-4 degC, whose error ~ h^2 f''' / 6 is far
below the interpolation error). Between nodes the cubic Hermite polynomial; outside the
table its end value is held (the cards say so).

The nodes are refined where needed: from 33 uniform nodes, every interval whose error at
four interior points exceeds ``tol`` is halved, until none does or the table would pass
``max_nodes``. A smooth law needs few nodes (a cubic polynomial is reproduced exactly); a
kink (a piecewise law switching form) gets nodes clustered at it. The largest error found
is stated in every card that carries the table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CHECK_FRACTIONS = np.array([0.2, 0.4, 0.6, 0.8])


def _slopes(law, T):
    if hasattr(law, "dlog10a_dT"):
        return np.asarray(law.dlog10a_dT(T), dtype=float)
    h = 1e-4
    return (np.asarray(law.log10a(T + h)) - np.asarray(law.log10a(T - h))) / (2 * h)


@dataclass(frozen=True, eq=False)
class HermiteTable:
    """log10 a at ascending nodes ``T`` (degC) with slopes ``slope`` (decades/degC)."""

    T: np.ndarray
    value: np.ndarray
    slope: np.ndarray

    def log10a(self, T):
        T = np.clip(np.asarray(T, dtype=float), self.T[0], self.T[-1])
        k = np.clip(np.searchsorted(self.T, T, side="right") - 1, 0, self.T.size - 2)
        h = self.T[k + 1] - self.T[k]
        s = (T - self.T[k]) / h
        h00, h10 = (1 + 2 * s) * (1 - s) ** 2, s * (1 - s) ** 2
        h01, h11 = s**2 * (3 - 2 * s), s**2 * (s - 1)
        v, d = self.value, self.slope
        return h00 * v[k] + h10 * h * d[k] + h01 * v[k + 1] + h11 * h * d[k + 1]


def _interval_errors(law, table):
    T = table.T
    inner = T[:-1, None] + np.diff(T)[:, None] * CHECK_FRACTIONS
    diff = table.log10a(inner.ravel()) - np.asarray(law.log10a(inner.ravel()), dtype=float)
    return np.abs(diff).reshape(inner.shape).max(axis=1)


def tabulate(law, T_min, T_max, *, margin=10.0, tol=1e-9, max_nodes=2001):
    """The table of ``law`` on [T_min - margin, T_max + margin] and its measured error.

    Returns ``(HermiteTable, max_error_decades)``; the error is the largest
    |table - law| at four interior points of every interval.
    """
    T = np.linspace(T_min - margin, T_max + margin, 33)
    while True:
        table = HermiteTable(T, np.asarray(law.log10a(T), dtype=float), _slopes(law, T))
        errors = _interval_errors(law, table)
        bad = np.flatnonzero(errors > tol)
        if bad.size == 0 or T.size + bad.size > max_nodes:
            return table, float(errors.max())
        T = np.sort(np.concatenate([T, 0.5 * (T[bad] + T[bad + 1])]))
