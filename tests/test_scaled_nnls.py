"""The QR-reduced NNLS of the Prony fits against scipy.optimize.nnls on the full problem.

Tolerances. Both solvers are backward stable (Householder transformations throughout), so
each returns the exact minimiser of a problem perturbed by O(eps) relative, on the same
passive set P; their solutions then differ by at most the least-squares perturbation
bound (Wedin; Golub & Van Loan, Matrix Computations, sec. 5.3.7)

    ||dx|| / ||x||  <~  eps kappa (1 + kappa ||r|| / (||A_P|| ||x||)),

kappa the condition number of the passive columns A_P, r the residual. Each comparison
allows ten times that (the constants of the bound are of order one). The residual norm is
stationary at the minimiser, so it agrees to round-off relative (1e-12) whatever the
condition.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import nnls

from smpvisco.identification.kramers_kronig import prony_design
from smpvisco.identification.scaled_nnls import RowScaledNNLS, _passive_set_search, nnls_qr

EPS = np.finfo(float).eps


def _check_against_scipy(A, weights, b, solver=None):
    scaled = A / weights[:, None]
    reference, r_ref = nnls(scaled, b, maxiter=50 * A.shape[1])
    x = (solver or RowScaledNNLS(A)).solve(weights, b)
    assert np.all(x >= 0.0)
    passive = reference > 0
    np.testing.assert_array_equal(x > 0, passive)
    s = np.linalg.svd(scaled[:, passive], compute_uv=False)
    kappa = s[0] / s[-1]
    size = np.linalg.norm(reference)
    bound = EPS * kappa * (1.0 + kappa * r_ref / (s[0] * size))
    assert np.linalg.norm(x - reference) <= 10.0 * bound * size
    assert np.linalg.norm(scaled @ x - b) == pytest.approx(r_ref, rel=1e-12, abs=1e-14)
    return kappa


@pytest.mark.parametrize("seed", range(6))
def test_random_designs_match_scipy(seed):
    rng = np.random.default_rng(seed)
    m, n = rng.integers(30, 300), rng.integers(2, 25)
    A = rng.normal(size=(m, n))
    b = rng.normal(size=m)  # about half the constraints active
    _check_against_scipy(A, np.exp(rng.normal(0.0, 1.0, m)), b)


@pytest.mark.parametrize("per_decade", [1, 2, 3, 5, 8])
@pytest.mark.parametrize("seed", range(3))
def test_prony_designs_of_the_gauss_newton_steps_match_scipy(per_decade, seed):
    """Stacked E'/E'' designs scaled by a model near the data, rhs near 1: the problems
    of the joint frequency fit's steps, up to 8 terms per decade (cond(A / w) to 1e12)."""
    rng = np.random.default_rng(100 * per_decade + seed)
    tau = 10.0 ** np.linspace(4.3, -4.3, int(8.6 * per_decade) + 1)
    S, L = prony_design(10.0 ** np.linspace(-4.0, 4.0, 161), tau)
    A = np.vstack([S, L])
    model = (A @ np.exp(rng.normal(0.0, 0.3, tau.size + 1))) * np.exp(
        rng.normal(0.0, 0.05, A.shape[0])
    )
    _check_against_scipy(A, model, 1.0 + rng.normal(0.0, 1e-3, A.shape[0]))


@pytest.mark.parametrize("per_decade", [1, 3, 5])
def test_sparse_solutions_of_prony_designs_match_scipy(per_decade):
    """Rhs of pure noise: most terms at zero, Lawson-Hanson on the reduced problem."""
    rng = np.random.default_rng(per_decade)
    tau = 10.0 ** np.linspace(5.0, -5.0, 10 * per_decade + 1)
    S, _ = prony_design(10.0 ** np.linspace(-4.0, 4.0, 161), tau)
    _check_against_scipy(S, np.exp(rng.normal(0.0, 1.0, S.shape[0])), rng.normal(1.0, 0.05, 161))


def test_feasible_unconstrained_minimiser_is_the_solution():
    rng = np.random.default_rng(7)
    A = rng.random((80, 6)) + np.eye(80, 6)
    x_true = rng.random(6) + 0.5
    b = A @ x_true + 1e-3 * rng.normal(size=80)
    expected = np.linalg.lstsq(A, b, rcond=None)[0]
    assert np.all(expected > 0)
    np.testing.assert_allclose(nnls_qr(A, b), expected, rtol=1e-12)


def test_rank_deficient_and_wide_designs_are_scipy_on_the_full_problem():
    """A repeated column (a zero pivot) and a design with fewer rows than columns: the
    original problem goes to scipy unchanged, so the solutions are scipy's, bit for bit."""
    rng = np.random.default_rng(3)
    A = rng.random((50, 4))
    A = np.column_stack([A, A[:, 1]])
    b = rng.random(50)
    w = np.exp(rng.normal(size=50))
    np.testing.assert_array_equal(RowScaledNNLS(A).solve(w, b), nnls(A / w[:, None], b)[0])
    wide = rng.random((5, 9))
    np.testing.assert_array_equal(nnls_qr(wide, b[:5]), nnls(wide, b[:5])[0])


def test_one_solver_serves_successive_steps():
    """The work buffer is overwritten and the last passive set is the next step's guess:
    each solve of one solver is still scipy's solution of its own problem, whether the
    guess holds (similar weights) or not (unrelated rhs)."""
    rng = np.random.default_rng(11)
    tau = 10.0 ** np.linspace(4.0, -4.0, 17)
    S, L = prony_design(10.0 ** np.linspace(-4.0, 4.0, 81), tau)
    A = np.vstack([S, L])
    solver = RowScaledNNLS(A)
    model = A @ np.exp(rng.normal(0.0, 0.3, tau.size + 1))
    for step in range(6):
        weights = model * np.exp(rng.normal(0.0, 0.05, A.shape[0]))
        spread = 1e-3 if step < 3 else 0.05  # later steps: sparser solutions
        _check_against_scipy(A, weights, rng.normal(1.0, spread, A.shape[0]), solver)


@pytest.mark.parametrize("start", ["empty", "full", "wrong"])
def test_passive_set_search_returns_the_solution_or_nothing(start):
    """From a poor guess the search either meets the optimality conditions (then it is
    scipy's solution) or gives up (None): it never returns a non-optimal point."""
    rng = np.random.default_rng(5)
    tau = 10.0 ** np.linspace(4.0, -4.0, 25)
    S, _ = prony_design(10.0 ** np.linspace(-4.0, 4.0, 161), tau)
    b = rng.normal(1.0, 0.05, 161)
    reference, _ = nnls(S, b, maxiter=50 * S.shape[1])
    R = np.linalg.qr(np.column_stack([S, b]), mode="r")
    guess = {
        "empty": np.zeros(S.shape[1], bool),
        "full": np.ones(S.shape[1], bool),
        "wrong": ~(reference > 0),
    }[start]
    found = _passive_set_search(R[:-1, :-1], R[:-1, -1], guess, tries=40)
    if found is not None:
        np.testing.assert_array_equal(found > 0, reference > 0)
        # a handful of active terms, their columns far from singular: round-off is below 1e-13
        np.testing.assert_allclose(found, reference, rtol=0, atol=1e-12 * reference.max())
