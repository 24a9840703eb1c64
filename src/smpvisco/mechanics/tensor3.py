"""Compiled (numba) algebra of symmetric 3 x 3 tensors for the material kernel.

The eigen-decomposition by cyclic Jacobi rotations (eigenvalues to high relative accuracy,
no LAPACK call per 3 x 3 matrix), the inverse and determinant by cofactors, the
push-forward b = s F C F^T, Sylvester's positive-definiteness test and the deviator. All
are inlined into the loops that call them (``jit.inline_jit``); they write into arrays
given by the caller and allocate nothing.
"""

from __future__ import annotations

import numpy as np

from smpvisco.mechanics.jit import inline_jit

# The three off-diagonal index pairs (p, q), p < q, in the order of a Jacobi sweep (and of
# the eigenvalue pairs of the spectral tangent).
PAIRS = np.array([[0, 1], [0, 2], [1, 2]])
_JACOBI_SWEEPS = 50


@inline_jit
def jacobi(a, x, v):
    """Eigenvalues x and eigenvectors v[:, j] of the symmetric 3 x 3 a (a is destroyed).

    Cyclic Jacobi rotations; an off-diagonal entry is set to zero once it is below
    round-off / 100 of both diagonal entries (then a rotation would not change them), so
    the loop ends with the diagonal exact to round-off.
    """
    for i in range(3):
        for j in range(3):
            v[i, j] = 1.0 if i == j else 0.0
    for _ in range(_JACOBI_SWEEPS):
        if a[0, 1] == 0.0 and a[0, 2] == 0.0 and a[1, 2] == 0.0:
            break
        for pq in range(3):
            p = PAIRS[pq, 0]
            q = PAIRS[pq, 1]
            apq = a[p, q]
            if apq == 0.0:
                continue
            g = 100.0 * abs(apq)
            if abs(a[p, p]) + g == abs(a[p, p]) and abs(a[q, q]) + g == abs(a[q, q]):
                a[p, q] = 0.0
                a[q, p] = 0.0
                continue
            h = a[q, q] - a[p, p]
            if abs(h) + g == abs(h):
                t = apq / h
            else:
                theta = 0.5 * h / apq
                t = 1.0 / (abs(theta) + np.sqrt(1.0 + theta * theta))
                if theta < 0.0:
                    t = -t
            c = 1.0 / np.sqrt(1.0 + t * t)
            s = t * c
            tau = s / (1.0 + c)
            h = t * apq
            a[p, p] -= h
            a[q, q] += h
            a[p, q] = 0.0
            a[q, p] = 0.0
            r = 3 - p - q
            g = a[r, p]
            h = a[r, q]
            a[r, p] = g - s * (h + g * tau)
            a[p, r] = a[r, p]
            a[r, q] = h + s * (g - h * tau)
            a[q, r] = a[r, q]
            for j in range(3):
                g = v[j, p]
                h = v[j, q]
                v[j, p] = g - s * (h + g * tau)
                v[j, q] = h + s * (g - h * tau)
    for i in range(3):
        x[i] = a[i, i]


@inline_jit
def push_forward(Fp, cv, scale, b, fc):
    """b = scale * F cv F^T, symmetrised (fc: 3 x 3 scratch)."""
    for i in range(3):
        for j in range(3):
            fc[i, j] = Fp[i, 0] * cv[0, j] + Fp[i, 1] * cv[1, j] + Fp[i, 2] * cv[2, j]
    for i in range(3):
        for j in range(i, 3):
            v = (
                0.5
                * scale
                * (
                    fc[i, 0] * Fp[j, 0]
                    + fc[i, 1] * Fp[j, 1]
                    + fc[i, 2] * Fp[j, 2]
                    + fc[j, 0] * Fp[i, 0]
                    + fc[j, 1] * Fp[i, 1]
                    + fc[j, 2] * Fp[i, 2]
                )
            )
            b[i, j] = v
            b[j, i] = v


@inline_jit
def positive_definite(b):
    """Sylvester's criterion for a symmetric 3 x 3 matrix."""
    minor2 = b[0, 0] * b[1, 1] - b[0, 1] * b[1, 0]
    det = (
        b[0, 0] * (b[1, 1] * b[2, 2] - b[1, 2] * b[2, 1])
        - b[0, 1] * (b[1, 0] * b[2, 2] - b[1, 2] * b[2, 0])
        + b[0, 2] * (b[1, 0] * b[2, 1] - b[1, 1] * b[2, 0])
    )
    return b[0, 0] > 0.0 and minor2 > 0.0 and det > 0.0


@inline_jit
def add_dev(b, out, accumulate):
    """out (+)= dev(b)."""
    third = (b[0, 0] + b[1, 1] + b[2, 2]) / 3.0
    for i in range(3):
        for j in range(3):
            v = b[i, j] - third if i == j else b[i, j]
            if accumulate:
                out[i, j] += v
            else:
                out[i, j] = v


@inline_jit
def inverse_and_det(Fp, Finv):
    """Finv = F^-1 by cofactors; returns det F."""
    c00 = Fp[1, 1] * Fp[2, 2] - Fp[1, 2] * Fp[2, 1]
    c01 = Fp[1, 2] * Fp[2, 0] - Fp[1, 0] * Fp[2, 2]
    c02 = Fp[1, 0] * Fp[2, 1] - Fp[1, 1] * Fp[2, 0]
    det = Fp[0, 0] * c00 + Fp[0, 1] * c01 + Fp[0, 2] * c02
    Finv[0, 0] = c00 / det
    Finv[1, 0] = c01 / det
    Finv[2, 0] = c02 / det
    Finv[0, 1] = (Fp[0, 2] * Fp[2, 1] - Fp[0, 1] * Fp[2, 2]) / det
    Finv[1, 1] = (Fp[0, 0] * Fp[2, 2] - Fp[0, 2] * Fp[2, 0]) / det
    Finv[2, 1] = (Fp[0, 1] * Fp[2, 0] - Fp[0, 0] * Fp[2, 1]) / det
    Finv[0, 2] = (Fp[0, 1] * Fp[1, 2] - Fp[0, 2] * Fp[1, 1]) / det
    Finv[1, 2] = (Fp[0, 2] * Fp[1, 0] - Fp[0, 0] * Fp[1, 2]) / det
    Finv[2, 2] = (Fp[0, 0] * Fp[1, 1] - Fp[0, 1] * Fp[1, 0]) / det
    return det
