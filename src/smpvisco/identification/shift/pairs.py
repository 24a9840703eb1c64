"""The pair chain both domains shift on: Newton on one pair, chain sums, re-referencing.

Neighbour pairs (sorted by temperature) give shifts d_k = log10 a_k - log10 a_{k+1}
(:func:`solve_on_overlap`, Newton on w . r(d) = 0 with the overlap held fixed within a
solve and recomputed until stable; a walk that stalls is finished by Brent's method between
its iterates, and a shift that is still not a root is flagged).

Chain and reference.  log10 a of the curve nearest T_ref is 0; the others are sums of the
neighbour shifts d along the chain (:func:`chain_sums`, covariance propagated through the
sums).  If T_ref is not a curve temperature, the chain is re-referenced
(:func:`rereference`): the local cubic through the ``REREFERENCE_POINTS`` curves nearest
T_ref, weighted by :func:`fit_sigma`, is subtracted at T_ref, its covariance propagated
through the linear map.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from itertools import pairwise
from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq

# Floor of the fit sigma, as a fraction of the median positive std (see fit_sigma): the
# zero-std reference point keeps a finite weight.
_WEIGHT_FLOOR = 0.1
# Segments used to interpolate log10 aT at an off-grid T_ref (see rereference).
REREFERENCE_POINTS = 4
# Newton steps per overlap (clipped to the caller's step, so also the reach of a walk), the
# step below which a walk has converged, and the overlap updates before giving up on a
# stable overlap.
_NEWTON_STEPS = 50
_NEWTON_TOL = 1e-13
_OVERLAP_UPDATES = 10
# Brent's tolerance on a stalled walk's root (decades): far below any shift's uncertainty.
_BRACKET_XTOL = 1e-12


class PairTerms(NamedTuple):
    """One evaluation of a pair of curves at shift d on fixed overlap masks.

    ``residual`` r (weighted), ``slope`` dr/dd, ``weights`` w (the smoothed dr/dd whose
    product with r is the solve's g(d) = w . r), ``data_jacobian`` dr/dy (None unless
    asked for) and ``weight_slope`` dw/dd (None unless asked for: Newton's exact slope).
    """

    residual: np.ndarray
    slope: np.ndarray
    weights: np.ndarray
    data_jacobian: np.ndarray | None = None
    weight_slope: np.ndarray | None = None


class PairSolveWarning(UserWarning):
    """A pair's shift is not a root of w . r(d) (see :class:`PairSolve`)."""


@dataclass(frozen=True)
class PairSolve:
    """One pair's solve: the shift ``d`` and the overlap ``masks`` it rests on.

    ``converged`` says whether ``d`` is a root of g(d) = w . r(d) on ``masks``; ``how``
    names the route: ``"newton"`` (the steps shrank below ``_NEWTON_TOL``), ``"bracketed"``
    (Newton stalled; Brent's method between two iterates of opposite g), ``"best iterate"``
    (no sign change of g among the iterates: the one of smallest |g|) or ``"overlap
    unstable"`` (the overlap still changed after ``_OVERLAP_UPDATES`` solves).  It unpacks
    as ``d, masks``.
    """

    d: float
    masks: tuple
    converged: bool
    how: str

    def __iter__(self):
        return iter((self.d, self.masks))


def _g(evaluate, masks, d: float) -> float:
    terms = evaluate(d, masks)
    return float(terms.weights @ terms.residual)


def _newton_on_masks(evaluate, masks, d: float, step: float):
    """Newton on g(d) = w . r(d) with the masks fixed.

    The slope is g'(d) = w . dr/dd + dw/dd . r where the evaluation (:class:`PairTerms`)
    gives dw/dd (the smooth weights move with d), so near a root the steps shrink
    quadratically; where that slope is not positive, or dw/dd is not given, the
    Gauss-Newton slope w . dr/dd alone. That one leaves out dw/dd . r, so its steps shrink
    only linearly, and where that term is large they overshoot by more than a factor two
    and oscillate about the root. Returns ``(d, converged, iterates)``, the iterates as
    ``(d, g)`` pairs, converged when a step fell below ``_NEWTON_TOL``.
    """
    iterates = []
    for _ in range(_NEWTON_STEPS):
        terms = evaluate(d, masks)
        r, smooth = terms.residual, terms.weights
        g, slope = float(smooth @ r), float(smooth @ terms.slope)
        if terms.weight_slope is not None:
            exact = slope + float(terms.weight_slope @ r)
            slope = exact if exact > 0 else slope
        iterates.append((d, g))
        if not slope > 0 or _oscillates(iterates):
            return d, False, iterates
        delta = -g / slope  # clipped to the step as np.clip would (a NaN stays NaN)
        delta = step if delta > step else (-step if delta < -step else delta)
        d += delta
        if abs(delta) < _NEWTON_TOL:
            return d, True, iterates
    return d, False, iterates


def _oscillates(iterates) -> bool:
    """g changed sign at each of the last two steps and |g| did not shrink over them: the
    walk circles the root (or leaves it) instead of closing in.  A walk that circles but
    shrinks |g| is left to go on: it may still converge, slowly (one on pyvisco's Eplexor
    sweeps shrinks |g| by 0.58 a step and meets the tolerance in 45 steps)."""
    if len(iterates) < 3:
        return False
    (_, g0), (_, g1), (_, g2) = iterates[-3:]
    alternating = (g0 < 0.0) != (g1 < 0.0) and (g1 < 0.0) != (g2 < 0.0)
    return alternating and abs(g2) >= abs(g0)


def _finish_stalled(evaluate, masks, iterates):
    """A stalled Newton walk finished: ``(d, converged, how)``.

    The last two consecutive iterates of opposite g bracket a root (g is continuous in d
    with the masks fixed: splines and polynomials of the shifted abscissae), which Brent's
    method finds to ``_BRACKET_XTOL``; without a sign change, the iterate of smallest |g|.
    """
    for (d0, g0), (d1, g1) in reversed(list(pairwise(iterates))):
        if g0 == 0.0 or g1 == 0.0:
            return (d0 if g0 == 0.0 else d1), True, "bracketed"
        if (g0 < 0.0) != (g1 < 0.0):
            lo, hi = min(d0, d1), max(d0, d1)
            root = brentq(lambda x: _g(evaluate, masks, x), lo, hi, xtol=_BRACKET_XTOL)
            return float(root), True, "bracketed"
    d_best, _ = min(iterates, key=lambda it: abs(it[1]))
    return d_best, False, "best iterate"


def solve_on_overlap(overlap, evaluate, d: float, step: float) -> PairSolve:
    """g(d) = w . r(d) = 0 for one pair of curves, the overlap held fixed within a solve
    and recomputed until it is stable.

    On each overlap, Newton steps (:func:`_newton_on_masks`); if they stall (the step cap
    reached, or a slope that is not positive), the root between the iterates by Brent's
    method (:func:`_finish_stalled`).  A shift that is not a root is flagged in the result
    and warned of (:class:`PairSolveWarning`).

    Parameters
    ----------
    overlap : callable
        d -> the masks of the overlapping points.
    evaluate : callable
        (d, masks) -> (r, jacobian, weights, data jacobian or None[, d weights/dd]) of
        the pair's residuals; with the fifth entry Newton takes the exact slope of g.
    d, step : float
        Start shift (decades) and the largest Newton step.

    Returns
    -------
    PairSolve
        Unpacks as ``(d, masks)``.
    """
    masks = overlap(d)
    for _ in range(_OVERLAP_UPDATES):
        d, converged, iterates = _newton_on_masks(evaluate, masks, d, step)
        how = "newton"
        if not converged:
            d, converged, how = _finish_stalled(evaluate, masks, iterates)
        new = overlap(d)
        if all(np.array_equal(a, b) for a, b in zip(new, masks, strict=True)):
            break
        masks = new
    else:
        converged, how = False, "overlap unstable"
    if not converged:
        warnings.warn(
            f"pair shift {d:.6g} decades is not a root of w . r(d) ({how})",
            PairSolveWarning,
            stacklevel=2,
        )
    return PairSolve(float(d), masks, converged, how)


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
