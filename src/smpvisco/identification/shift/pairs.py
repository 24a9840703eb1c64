"""The pair chain both domains shift on: Newton on one pair, chain sums, re-referencing.

Neighbour pairs (sorted by temperature) give shifts d_k = log10 a_k - log10 a_{k+1}
(:func:`solve_on_overlap`, Newton on w . r(d) = 0 with the overlap held fixed within a
solve and recomputed until stable).

Chain and reference.  log10 a of the curve nearest T_ref is 0; the others are sums of the
neighbour shifts d along the chain (:func:`chain_sums`, covariance propagated through the
sums).  If T_ref is not a curve temperature, the chain is re-referenced
(:func:`rereference`): the local cubic through the ``REREFERENCE_POINTS`` curves nearest
T_ref, weighted by :func:`fit_sigma`, is subtracted at T_ref, its covariance propagated
through the linear map.
"""

from __future__ import annotations

import numpy as np

# Floor of the fit sigma, as a fraction of the median positive std (see fit_sigma): the
# zero-std reference point keeps a finite weight.
_WEIGHT_FLOOR = 0.1
# Segments used to interpolate log10 aT at an off-grid T_ref (see rereference).
REREFERENCE_POINTS = 4


def solve_on_overlap(overlap, evaluate, d: float, step: float):
    """Newton on w . r(d) = 0 for one pair of curves, the overlap held fixed within a solve
    and recomputed until it is stable.

    Parameters
    ----------
    overlap : callable
        d -> the masks of the overlapping points.
    evaluate : callable
        (d, masks) -> (r, jacobian, weights, ...) of the pair's residuals.
    d, step : float
        Start shift (decades) and the largest Newton step.

    Returns
    -------
    (float, masks)
    """
    masks = overlap(d)
    for _ in range(10):
        for _ in range(50):
            r, jac, smooth, _ = evaluate(d, masks)
            slope = float(smooth @ jac)
            if not slope > 0:
                break
            delta = float(np.clip(-(smooth @ r) / slope, -step, step))
            d += delta
            if abs(delta) < 1e-13:
                break
        new = overlap(d)
        if all(np.array_equal(a, b) for a, b in zip(new, masks, strict=True)):
            break
        masks = new
    return d, masks


def chain_sums(d, cov_d, ref):
    """log10 aT along the chain with the reference segment at 0, and its covariance."""
    n = d.size + 1
    L = np.zeros((n, d.size))
    for k in range(n):
        if k < ref:
            L[k, k:ref] = 1.0
        elif k > ref:
            L[k, ref:k] = -1.0
    return L @ d, L @ cov_d @ L.T


def fit_sigma(std: np.ndarray) -> np.ndarray:
    """sqrt(std^2 + floor^2), floor = ``_WEIGHT_FLOOR`` x the median positive finite std; a
    non-finite std counts as 0 (only the floor is left)."""
    positive = std[np.isfinite(std) & (std > 0)]
    floor = _WEIGHT_FLOOR * np.median(positive) if positive.size else 1.0
    return np.sqrt(np.where(np.isfinite(std), std, 0.0) ** 2 + max(floor, 1e-12) ** 2)


def rereference(T, A, cov, *, T_ref, sigma, n_local=None, order=3):
    """Subtract a local cubic interpolation of log10 aT at T_ref.

    Only the ``n_local`` segments nearest to T_ref enter: a global low-order polynomial
    (the first version) carries its shape error into every shift factor as a common offset
    (0.03 decades on a WLF-shaped shift, ten times the reported uncertainty), whereas the
    cubic through the four neighbours around T_ref (Lagrange weights of order one, so the
    noise is not amplified) has an error of order h^4 times the fourth derivative.
    The covariance is propagated through the linear map.
    """
    n_local = REREFERENCE_POINTS if n_local is None else n_local
    idx = np.argsort(np.abs(T - T_ref))[: min(n_local, T.size)]
    order = min(order, idx.size - 1)
    scale = max(0.5 * np.ptp(T[idx]), 1e-12)
    V = np.vander((T[idx] - T_ref) / scale, order + 1)
    W = 1.0 / sigma[idx] ** 2
    coef_map = np.linalg.solve(V.T @ (W[:, None] * V), V.T * W)  # coefficients = map @ A
    c = np.zeros(T.size)
    c[idx] = coef_map[-1]  # the constant term is the value at T_ref
    offset = float(c @ A)
    M = np.eye(T.size) - np.outer(np.ones(T.size), c)
    return A - offset, M @ cov @ M.T, offset
