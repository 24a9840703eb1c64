"""Non-negative least squares through the QR factors of a tall design.

The Gauss-Newton loops of the Prony fits on a fixed grid
(:mod:`smpvisco.identification.least_squares_grid`, the joint E'/E'' fit of
:mod:`smpvisco.identification.frequency_prony`) solve, at every step,
min || (A / w) x - b ||_2 over x >= 0 with the design A fixed and the row weights w (the
current model) changing. With m rows and n < m columns, the Householder QR of the
augmented [A / w | b] = Q R gives an n x n triangle R and c = (Q^T b)[:n] with

    || (A / w) x - b ||^2 = || R x - c ||^2 + r_(n+1)^2

for every x, so both problems have the same minimiser under x >= 0. Householder QR is
backward stable, so the reduced problem is the original one perturbed by O(eps) relative,
as the Lawson-Hanson solver (``scipy.optimize.nnls``, itself Householder-based) perturbs it:
the two solutions agree to round-off times the condition of the passive columns
(tests/test_scaled_nnls.py). No normal equations are formed (they would square the
condition of these ill-conditioned designs).

On the reduced problem the unconstrained minimiser R^-1 c is tried first: when all its
entries are positive it is the constrained minimiser as well (the problem is convex and
the minimiser is feasible), which is the case at most steps of these fits, where nearly
every term is active. Otherwise the search starts from the terms positive at the previous
step (or in R^-1 c, at the first): a set's least-squares solution is the NNLS solution when
it is positive and no other term's gradient points into the feasible side (the optimality
conditions of the convex problem, checked as computed); else terms that went <= 0 leave
the set or the one of largest gradient joins, a few times. Failing that, Lawson-Hanson
runs on the n x n problem instead of the m x n one. A triangle with a vanishing diagonal
(a design of, numerically, lower rank) is left to Lawson-Hanson on the original problem.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dgeqrf, dtrtrs
from scipy.optimize import nnls

# |R_jj| below this fraction of the largest, times n: treated as rank-deficient
_RANK_TOLERANCE = np.finfo(float).eps
# passive sets tried from the guess before Lawson-Hanson takes over
_GUESSES = 6


class RowScaledNNLS:
    """min || (A / w[:, None]) x - b ||_2, x >= 0, for one design A and many (w, b).

    Parameters
    ----------
    A : array_like
        The (m, n) design.
    maxiter : int, optional
        Lawson-Hanson's iteration limit (default 50 n); reaching it raises RuntimeError.
    """

    def __init__(self, A, maxiter=None):
        self._A = np.asfortranarray(A, dtype=float)
        m, n = self._A.shape
        self.maxiter = 50 * n if maxiter is None else int(maxiter)
        # one buffer for all steps: the factorisation overwrites it in place
        self._work = np.empty((m, n + 1), order="F") if m > n else None
        self._passive = None  # the last solution's positive terms: the next step's guess

    def solve(self, weights, b) -> np.ndarray:
        """The non-negative solution for row weights ``weights`` (None: all 1) and rhs ``b``."""
        m, n = self._A.shape
        b = np.asarray(b, dtype=float)
        w = np.ones(m) if weights is None else np.asarray(weights, dtype=float)
        if self._work is None:  # no more rows than columns: nothing to reduce
            return nnls(self._A / w[:, None], b, maxiter=self.maxiter)[0]
        work = self._work
        np.divide(self._A, w[:, None], out=work[:, :n])
        work[:, n] = b
        qr, _, _, info = dgeqrf(work, overwrite_a=1)
        c = qr[:n, n].copy()
        if info != 0 or not _full_rank(qr, n):
            return nnls(self._A / w[:, None], b, maxiter=self.maxiter)[0]
        z, info = dtrtrs(qr[:n, :n], c)  # reads the upper triangle only
        if info == 0 and z.min() > 0.0:  # NaN fails too
            self._passive = None
            return z
        R = np.triu(qr[:n, :n])
        guess = (z > 0.0) if self._passive is None else self._passive
        x = _passive_set_search(R, c, guess)
        if x is None:
            x = nnls(R, c, maxiter=self.maxiter)[0]
        self._passive = x > 0.0
        return x


def _full_rank(qr, n) -> bool:
    """Whether the leading n x n triangle of the factorisation ``qr`` has no vanishing pivot."""
    diagonal = np.abs(qr.diagonal()[:n])
    return bool(diagonal.min() > n * _RANK_TOLERANCE * diagonal.max())


def _passive_set_search(R, c, passive, tries=_GUESSES):
    """The NNLS solution of (R, c) found from the columns ``passive``, or None.

    Each set's least-squares solution is tried: terms it makes <= 0 leave the set; if all
    are positive and the gradient R^T (c - R x) is <= 0 on every other column (no zero
    term could grow and lower the residual), as computed, x meets the optimality
    conditions and is returned; otherwise the column of largest gradient joins. None after
    ``tries`` sets (or a singular one): Lawson-Hanson decides (a tie at round-off too)."""
    passive = np.array(passive, dtype=bool)
    for _ in range(tries):
        columns = np.flatnonzero(passive)
        y = _least_squares_on(R, c, columns)
        if y is None:
            return None
        if y.size and not y.min() > 0.0:
            passive[columns[~(y > 0.0)]] = False  # NaN leaves too
            continue
        x = np.zeros(R.shape[1])
        x[columns] = y
        gradient = R.T @ (c - R @ x)
        gradient[columns] = 0.0
        if np.all(gradient <= 0.0):
            return x
        passive[int(np.argmax(gradient))] = True
    return None


def _least_squares_on(R, c, columns):
    """min || R[:, columns] y - c || by Householder QR, None if that block is singular."""
    k = columns.size
    if k == 0:
        return np.zeros(0)
    work = np.empty((R.shape[0], k + 1), order="F")
    work[:, :k] = R[:, columns]
    work[:, k] = c
    qr, _, _, info = dgeqrf(work, overwrite_a=1)
    if info != 0 or not _full_rank(qr, k):
        return None
    y, info = dtrtrs(qr[:k, :k], qr[:k, k].copy())
    return y if info == 0 else None


def nnls_qr(A, b, maxiter=None) -> np.ndarray:
    """min || A x - b ||_2 over x >= 0 through the QR of A (module docstring)."""
    return RowScaledNNLS(A, maxiter).solve(None, b)
