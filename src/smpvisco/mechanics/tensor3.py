"""Compiled (numba) algebra of symmetric 3 x 3 tensors for the material kernel.

The eigen-decomposition by cyclic Jacobi rotations of several matrices in lockstep
(eigenvalues to high relative accuracy, no LAPACK call per 3 x 3 matrix), the inverse and
determinant by cofactors, the push-forward b = s F C F^T, Sylvester's positive-definiteness
test and the deviator. All are inlined into the loops that call them (``jit.inline_jit``);
they write into arrays given by the caller and allocate nothing. The material kernel runs
the Jacobi rotations on groups of points in packed arithmetic
(:mod:`smpvisco.mechanics.lanes`, bitwise :func:`jacobi_lanes`, which the tests keep as
its reference).
"""

from __future__ import annotations

import numpy as np

from smpvisco.mechanics.jit import inline_jit

# The three off-diagonal index pairs (p, q), p < q, in the order of a Jacobi sweep (and of
# the eigenvalue pairs of the spectral tangent).
PAIRS = np.array([[0, 1], [0, 2], [1, 2]])
_JACOBI_SWEEPS = 50


@inline_jit
def _rotation(app, aqq, apq, arp, arq):
    """One Jacobi rotation annihilating a_pq of a symmetric 3 x 3 (r the third index).

    Returns the new (a_pp, a_qq, a_rp, a_rq) and the rotation's (s, tau), s = 0 when no
    rotation is needed (a_pq already zero, or below round-off / 100 of both diagonal
    entries, when a rotation would not change them: a_pq is then set to zero).
    """
    g = 100.0 * abs(apq)
    if apq == 0.0 or (abs(app) + g == abs(app) and abs(aqq) + g == abs(aqq)):
        return app, aqq, arp, arq, 0.0, 0.0
    h = aqq - app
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
    return (app - h, aqq + h, arp - s * (arq + arp * tau), arq + s * (arp - arq * tau), s, tau)


@inline_jit
def _rotate_columns(vp, vq, s, tau):
    """Columns p and q of the eigenvector matrix after the rotation (s, tau)."""
    if s == 0.0:
        return vp, vq
    return vp - s * (vq + vp * tau), vq + s * (vp - vq * tau)


@inline_jit
def _rotate_lanes(a, v, flags, count, pqr):
    """The Jacobi rotation of pair (p, q) (r the third index) for every flagged matrix."""
    p, q, r = pqr
    for lane in range(count):
        if not flags[lane]:
            continue
        app, aqq, arp, arq, s, tau = _rotation(
            a[lane, p, p], a[lane, q, q], a[lane, p, q], a[lane, r, p], a[lane, r, q]
        )
        a[lane, p, p], a[lane, q, q], a[lane, p, q], a[lane, q, p] = app, aqq, 0.0, 0.0
        a[lane, r, p], a[lane, p, r], a[lane, r, q], a[lane, q, r] = arp, arp, arq, arq
        if s != 0.0:
            for j in range(3):
                vp, vq = _rotate_columns(v[lane, j, p], v[lane, j, q], s, tau)
                v[lane, j, p], v[lane, j, q] = vp, vq


@inline_jit
def jacobi_lanes(a, x, v, count, flags):
    """:func:`jacobi` of the matrices a[:count] (destroyed) in lockstep: x[l], v[l] of a[l].

    Each matrix takes exactly the rotations it takes alone, so the results are bitwise
    those of :func:`jacobi`; a matrix drops out at the sweep where its off-diagonal
    entries are all zero. Why: the rotations of one matrix form a chain of dependent
    divisions and square roots (latency-bound), those of different matrices are
    independent, so rotating one pair of every matrix in turn lets the processor overlap
    the chains. flags: int scratch of at least ``count`` entries.
    """
    for lane in range(count):
        for i in range(3):
            for j in range(3):
                v[lane, i, j] = 1.0 if i == j else 0.0
    for _ in range(_JACOBI_SWEEPS):
        left = 0
        for lane in range(count):
            zero = a[lane, 0, 1] == 0.0 and a[lane, 0, 2] == 0.0 and a[lane, 1, 2] == 0.0
            flags[lane] = not zero
            left += flags[lane]
        if left == 0:
            break
        _rotate_lanes(a, v, flags, count, (0, 1, 2))
        _rotate_lanes(a, v, flags, count, (0, 2, 1))
        _rotate_lanes(a, v, flags, count, (1, 2, 0))
    for lane in range(count):
        for i in range(3):
            x[lane, i] = a[lane, i, i]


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
