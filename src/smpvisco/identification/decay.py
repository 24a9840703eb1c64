"""exp(-t / tau) of a (points x terms) array of ratios, without libm's slow underflow path.

The Prony designs and relaxation moduli span many decades of t / tau, and for half their
entries or more t / tau is so large that exp(-t / tau) underflows to 0. libm takes a slow
path for every such argument (it raises the underflow flag), a few times the cost of an
ordinary one. :func:`decay` writes those zeros directly and evaluates ``np.exp`` only on
the rest, as one contiguous array as before: the same floating-point numbers
(tests/test_decay.py compares them bit for bit).
"""

from __future__ import annotations

import numpy as np

# exp(-x) is below half the smallest subnormal (and rounds to 0.0) for x > 745.2
_UNDERFLOW = 750.0


def decay(ratio) -> np.ndarray:
    """exp(-ratio) elementwise: 0.0 where ratio >= 750, NaN where ratio is NaN."""
    ratio = np.asarray(ratio, dtype=float)
    out = np.zeros(ratio.shape)
    keep = ~(ratio >= _UNDERFLOW)  # NaN kept: exp(-NaN) is NaN
    out[keep] = np.exp(-ratio[keep])
    return out
