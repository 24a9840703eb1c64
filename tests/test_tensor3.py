"""The lockstep Jacobi eigen-decomposition of the material kernel (``tensor3.jacobi_lanes``)
against LAPACK (numpy.linalg.eigh), on random and on nearly degenerate symmetric tensors."""

import numpy as np
import pytest
from numba import njit

from smpvisco.mechanics.tensor3 import jacobi_lanes


@njit
def _lanes(a, count):
    """jacobi_lanes of a[:count] (a copy: the input is destroyed)."""
    work = a.copy()
    x = np.empty((a.shape[0], 3))
    v = np.empty((a.shape[0], 3, 3))
    flags = np.empty(a.shape[0])
    jacobi_lanes(work, x, v, count, flags)
    return x, v


def _rotation(rng):
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    return q


def _tensors(kind, n=200, seed=3):
    rng = np.random.default_rng(seed)
    if kind == "random":
        F = np.eye(3) + 0.3 * rng.standard_normal((n, 3, 3))
        return F @ np.swapaxes(F, 1, 2)
    out = []
    for i in range(n):  # two (or three) eigenvalues a relative gap apart, rotated
        gap = 10.0 ** rng.uniform(-16, -4) if i % 4 else 0.0
        lam = 1.0 + 0.2 * rng.uniform(-1, 1)
        third = lam * (1.0 + gap) if i % 3 == 0 else 1.0 / lam**2
        R = _rotation(rng)
        out.append(R @ np.diag([lam, lam * (1.0 + gap), third]) @ R.T)
    out = np.array(out)
    return 0.5 * (out + np.swapaxes(out, 1, 2))  # exactly symmetric, as push_forward's


@pytest.mark.parametrize("kind", ["random", "nearly_degenerate"])
def test_eigen_pairs_agree_with_lapack(kind):
    a = _tensors(kind)
    x, v = _lanes(a, a.shape[0])
    scale = np.abs(a).max(axis=(1, 2))
    # Both solvers are backward stable: eigenvalues within a few eps x ||a|| of each other
    # (1e-14 is ~45 eps, the norm of the matrices ~1-4).
    ref = np.linalg.eigvalsh(a)
    assert np.all(np.abs(np.sort(x, axis=1) - ref).max(axis=1) <= 1e-14 * scale)
    # The eigenvectors are not unique within a (nearly) degenerate pair, so the check is the
    # decomposition itself: orthonormal, and V diag(x) V^T reproduces a to round-off.
    eye = np.einsum("pki,pkj->pij", v, v)
    assert np.abs(eye - np.eye(3)).max() <= 1e-14
    rebuilt = np.einsum("pik,pk,pjk->pij", v, x, v)
    assert np.all(np.abs(rebuilt - a).max(axis=(1, 2)) <= 1e-14 * scale)


def test_lockstep_is_bitwise_one_matrix_at_a_time():
    """Each matrix takes the rotations it takes alone, whatever the others need."""
    a = np.concatenate([_tensors("random", 20), _tensors("nearly_degenerate", 20), np.eye(3)[None]])
    x, v = _lanes(a, a.shape[0])
    for i in range(a.shape[0]):
        xi, vi = _lanes(a[i : i + 1], 1)
        assert np.array_equal(xi[0], x[i]) and np.array_equal(vi[0], v[i])


def test_only_the_first_count_matrices_are_touched():
    a = _tensors("random", 6)
    x, v = _lanes(a, 4)
    xi, vi = _lanes(a[:4], 4)
    assert np.array_equal(x[:4], xi) and np.array_equal(v[:4], vi)
