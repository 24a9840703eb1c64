"""Compiled (numba) update of one Maxwell branch at W points at once (structure of arrays).

The material kernel (:mod:`smpvisco.mechanics.kernel`) takes its points in groups of
:data:`W`; for each branch, the points of a group at which it is active go through the
return map together, each quantity of the W points one row of a (rows, W) work array
(:func:`rows`). Why: the update of one branch-point is a chain of dependent divisions,
square roots and multiply-adds that a scalar loop cannot overlap, and the same chain at W
points can share one packed (SIMD) instruction. The transcendentals are
:mod:`smpvisco.mechanics.lane_math`'s, plain arithmetic that packs as well (numpy's are
calls, which LLVM leaves scalar).

What LLVM needs to pack a loop over the lanes, found by reading the compiled code: every
row index in its body a constant (a row index that is a loop variable hides from it that
the rows read and written are disjoint, and it leaves the lanes unpacked: hence the calls
with constant arguments, one per term or row), and no select that stores back the value
it read (which becomes masked loads and stores of every operand, slower than the
arithmetic): such updates are written in exact arithmetic forms instead (the comments
say why each is exact).

Each lane does exactly the operations of the one-branch helpers
(``tensor3.jacobi_lanes``, ``branch_update.return_map_lanes``, ``branch_result``,
``add_principal``, ``spatial_tangent.spectral_tangent`` and ``pull_back``) in their order;
a lane that has converged or is not active gets a rotation by zero or adds zero. So every
result is bitwise theirs (``tests/test_lanes.py`` checks the kernel against the one-point
loop it replaced). A masked lane (a branch frozen or relaxed at that point, or a point past
the end of the range) is given the identity, so that its arithmetic stays finite.

Length: one return map written out for W lanes. Each term is its own small inlined call with
constant row arguments (what LLVM needs to pack it), so the map's stages take many short
functions that share the work rows' layout; split over modules they would share it still.
"""

from __future__ import annotations

import numpy as np

from smpvisco.mechanics import lane_math
from smpvisco.mechanics.branch_update import NOT_CONVERGED, NOT_POSITIVE_DEFINITE, OK, Q_DEV
from smpvisco.mechanics.jit import inline_jit, piece
from smpvisco.mechanics.spatial_tangent import SYM_I, SYM_M
from smpvisco.mechanics.tensor3 import PAIRS

# Lanes per group: two AVX2 registers of doubles, so that two independent chains are in
# flight per packed instruction.
W = 8
_JACOBI_SWEEPS = 50
# Lane status (the LST row) besides the kernel's codes: no update at this lane, and active
# but not yet through its trial strains.
INACTIVE = -1.0
PENDING = -2.0


def _layout(sizes):
    """First row of each named block, and the total."""
    at, out = 0, {}
    for name, size in sizes:
        out[name] = at
        at += size
    return out, at


_LAYOUT = [
    # the group's points, kept over the branches
    ("F", 9),
    ("FI", 9),
    ("CSUM", 9),
    ("TAU", 9),
    ("A6", 54),
    ("REL", 9),
    ("RELF", 1),
    ("PST", 1),
    ("PVAL", 1),
    ("ISO", 1),
    ("BAD", 1),
    ("J", 1),
    ("KJ2", 1),
    ("B", 9),
    ("P", 9),
    # the branch at hand
    ("K", 1),
    # the local Newton's state, twice (NEWTON0 the one read after it, see return_map)
    ("NEWTON0", 11),
    ("NEWTON1", 11),
    ("CV", 9),
    ("A", 6),
    ("V", 9),
    ("ETR", 3),
    ("MEAN", 1),
    ("W", 2),
    ("E", 3),
    ("EM", 3),
    ("VOL", 1),
    ("TP", 3),
    ("FA", 9),
    ("NCV", 9),
    ("MQ", 9),
    ("C", 9),
    ("NN", 27),
    ("LEFT", 36),
    ("RIGHT", 54),
]
_ROWS, ROWS = _layout(_LAYOUT)
R_F, R_FI, R_CSUM, R_TAU, R_A6 = (_ROWS[k] for k in ("F", "FI", "CSUM", "TAU", "A6"))
R_REL, R_RELF, R_PST, R_PVAL, R_ISO = (_ROWS[k] for k in ("REL", "RELF", "PST", "PVAL", "ISO"))
R_K, R_CV, R_V, R_ETR = (_ROWS[k] for k in ("K", "CV", "V", "ETR"))
R_MEAN, R_W, R_E, R_EM = (_ROWS[k] for k in ("MEAN", "W", "E", "EM"))
R_VOL, R_TP = _ROWS["VOL"], _ROWS["TP"]
# A block of the local Newton's state: d (2), last update, expm1(2e) and the inverse
# Jacobian at the solution (3, 4; the latter written into NEWTON0's after the iterations,
# see return_map), the lane status.
N_D, N_LAST, N_EMF, N_INV, N_LST = 0, 2, 3, 6, 10
R_NEWTON0, R_NEWTON1 = _ROWS["NEWTON0"], _ROWS["NEWTON1"]
R_D, R_LAST, R_EMF = R_NEWTON0 + N_D, R_NEWTON0 + N_LAST, R_NEWTON0 + N_EMF
R_INV, R_LST = R_NEWTON0 + N_INV, R_NEWTON0 + N_LST
R_FA, R_NCV, R_MQ, R_C, R_NN = (_ROWS[k] for k in ("FA", "NCV", "MQ", "C", "NN"))
R_LEFT, R_RIGHT = _ROWS["LEFT"], _ROWS["RIGHT"]
R_J, R_KJ2, R_B, R_P = (_ROWS[k] for k in ("J", "KJ2", "B", "P"))
R_BAD = _ROWS["BAD"]
# The pull-back's full spatial tangent, and then A, in the rows of the rank-one factors
# (LEFT and RIGHT, adjacent: 90 rows), free once every branch is added.
R_FULL = R_LEFT
# The pull-back's half-way product in the rows of the branch at hand (from K to NN: 126
# rows), free then too.
R_HALF = _ROWS["K"]
# Row of a6 (6 x 9) of the symmetric pair (i, m): spatial_tangent.SYM_I/SYM_M inverted.
SYM = np.array([[0, 3, 4], [3, 1, 5], [4, 5, 2]])
# The symmetric trial tensor, Jacobi's working matrix: a_rs at row A_RS.
A00, A11, A22 = _ROWS["A"], _ROWS["A"] + 1, _ROWS["A"] + 2
A01, A02, A12 = _ROWS["A"] + 3, _ROWS["A"] + 4, _ROWS["A"] + 5
# Row of a_rs for (r, s) in C order, and of a_aa (the eigenvalues after Jacobi).
A_ROW = np.array([A00, A01, A02, A01, A11, A12, A02, A12, A22])
X_ROW = np.array([A00, A11, A22])


@inline_jit
def rows(store, at):
    """The (ROWS, W) work array of a group, without a memory owner (``jit.piece``)."""
    return piece(store, at, (ROWS, W))


@inline_jit
def trial_tensors(S):
    """b = F C_v^-1 F^T (``tensor3.push_forward`` with scale 1) of each active lane into
    the A rows, the identity elsewhere; the eigenvectors V start as the identity. F C_v^-1
    goes through the FA rows (free until ``branch_results``)."""
    for lane in range(W):
        for i in range(3):
            for j in range(3):
                S[R_FA + 3 * i + j, lane] = (
                    S[R_F + 3 * i, lane] * S[R_CV + j, lane]
                    + S[R_F + 3 * i + 1, lane] * S[R_CV + 3 + j, lane]
                    + S[R_F + 3 * i + 2, lane] * S[R_CV + 6 + j, lane]
                )
    for lane in range(W):
        on = S[R_LST, lane] != INACTIVE
        for i in range(3):
            for j in range(i, 3):
                v = (
                    0.5
                    * 1.0
                    * (
                        S[R_FA + 3 * i, lane] * S[R_F + 3 * j, lane]
                        + S[R_FA + 3 * i + 1, lane] * S[R_F + 3 * j + 1, lane]
                        + S[R_FA + 3 * i + 2, lane] * S[R_F + 3 * j + 2, lane]
                        + S[R_FA + 3 * j, lane] * S[R_F + 3 * i, lane]
                        + S[R_FA + 3 * j + 1, lane] * S[R_F + 3 * i + 1, lane]
                        + S[R_FA + 3 * j + 2, lane] * S[R_F + 3 * i + 2, lane]
                    )
                )
                S[A_ROW[3 * i + j], lane] = v if on else (1.0 if i == j else 0.0)
        for r in range(9):
            S[R_V + r, lane] = 1.0 if r % 4 == 0 else 0.0


@inline_jit
def _rotate(S, entries, cols):
    """``tensor3._rotation`` and ``_rotate_columns`` of one pair at every lane: a_pq -> 0;
    entries = the rows of (a_pq, a_pp, a_qq, a_rp, a_rq), cols = the first rows of
    eigenvector columns p and q."""
    pq, pp, qq, rp, rq = entries
    vp0, vq0 = cols
    for lane in range(W):
        app = S[pp, lane]
        aqq = S[qq, lane]
        apq = S[pq, lane]
        arp = S[rp, lane]
        arq = S[rq, lane]
        g = 100.0 * abs(apq)
        skip = apq == 0.0 or (abs(app) + g == abs(app) and abs(aqq) + g == abs(aqq))
        h = aqq - app
        theta = 0.5 * h / apq
        # t = apq / h or +-1 / (|theta| + sqrt(1 + theta^2)) as one division: -(1 / x) and
        # (-1) / x are the same number
        small = abs(h) + g == abs(h)
        num = apq if small else (-1.0 if theta < 0.0 else 1.0)
        den = h if small else abs(theta) + np.sqrt(1.0 + theta * theta)
        t = 0.0 if skip else num / den
        c = 1.0 / np.sqrt(1.0 + t * t)
        s = t * c
        tau = s / (1.0 + c)
        h = t * apq
        # Written unconditionally, without a select (which LLVM turns into masked loads and
        # stores, slow): a skipped rotation has t = 0, so s = tau = +-0 and h = +-0, and
        # x - (+-0) is x except for x = -0.0. The eigenvectors start as the identity and a
        # sum or difference is -0.0 only with a -0.0 operand, so they never hold one; an
        # eigenvalue of -0.0 fails as 0.0 does (not > 0); a zero off-diagonal entry may
        # change the sign of its zero, which only zero tests (equal for both) and further
        # zero products read. So the results are bitwise those of a skipped rotation.
        S[pp, lane] = app - h
        S[qq, lane] = aqq + h
        S[rp, lane] = arp - s * (arq + arp * tau)
        S[rq, lane] = arq + s * (arp - arq * tau)
        S[pq, lane] = 0.0
        for j in range(3):
            vp = S[vp0 + 3 * j, lane]
            vq = S[vq0 + 3 * j, lane]
            S[vp0 + 3 * j, lane] = vp - s * (vq + vp * tau)
            S[vq0 + 3 * j, lane] = vq + s * (vp - vq * tau)


@inline_jit
def jacobi(S):
    """``tensor3.jacobi_lanes`` of the A rows at every lane: cyclic sweeps until every
    lane's off-diagonal entries are zero (a lane done earlier is rotated by zero, which
    leaves it bitwise as it is). Eigenvalues on the diagonal rows, eigenvectors in V."""
    for _ in range(_JACOBI_SWEEPS):
        left = 0
        for lane in range(W):
            left += (S[A01, lane] != 0.0) | (S[A02, lane] != 0.0) | (S[A12, lane] != 0.0)
        if left == 0:
            break
        _rotate(S, (A01, A00, A11, A02, A12), (R_V + 0, R_V + 1))
        _rotate(S, (A02, A00, A22, A01, A12), (R_V + 0, R_V + 2))
        _rotate(S, (A12, A11, A22, A01, A02), (R_V + 1, R_V + 2))


@inline_jit
def trial_strains(S):
    """``branch_update.trial_strains`` at the active lanes: NOT_POSITIVE_DEFINITE unless
    all eigenvalues are positive, else the deviatoric trial strains and their mean."""
    for lane in range(W):
        x0, x1, x2 = S[A00, lane], S[A11, lane], S[A22, lane]
        inactive = S[R_LST, lane] == INACTIVE
        bad = not inactive and not (x0 > 0.0 and x1 > 0.0 and x2 > 0.0)
        # old + (new - old) * 1 or 0 (exact, see _start_return_map): not a masked store
        S[R_LST, lane] += (NOT_POSITIVE_DEFINITE - S[R_LST, lane]) * bad
        skip = inactive or bad
        x0 = 1.0 if skip else x0
        x1 = 1.0 if skip else x1
        x2 = 1.0 if skip else x2
        e0 = 0.5 * lane_math.log(x0)
        e1 = 0.5 * lane_math.log(x1)
        e2 = 0.5 * lane_math.log(x2)
        mean = (e0 + e1 + e2) / 3.0
        S[R_ETR, lane] = e0 - mean
        S[R_ETR + 1, lane] = e1 - mean
        S[R_ETR + 2, lane] = e2 - mean
        S[R_MEAN, lane] = mean


@inline_jit
def _jac_inv(z0, z1, z2, w, kw):
    """``branch_update._jac_inv``: (inv00, inv01, inv10, inv11)."""
    s00 = (
        z0 * Q_DEV[0, 0] * Q_DEV[0, 0]
        + z1 * Q_DEV[1, 0] * Q_DEV[1, 0]
        + z2 * Q_DEV[2, 0] * Q_DEV[2, 0]
    )
    s01 = (
        z0 * Q_DEV[0, 0] * Q_DEV[0, 1]
        + z1 * Q_DEV[1, 0] * Q_DEV[1, 1]
        + z2 * Q_DEV[2, 0] * Q_DEV[2, 1]
    )
    s11 = (
        z0 * Q_DEV[0, 1] * Q_DEV[0, 1]
        + z1 * Q_DEV[1, 1] * Q_DEV[1, 1]
        + z2 * Q_DEV[2, 1] * Q_DEV[2, 1]
    )
    a = w + 2.0 * kw * s00
    b = 2.0 * kw * s01
    d = w + 2.0 * kw * s11
    det = a * d - b * b
    return d / det, -b / det, -b / det, a / det


@inline_jit
def _start_return_map(S):
    """``return_map_lanes``' start: weights, the linearised d, lanes pending -> running.
    Returns the number of running lanes."""
    running = 0
    for lane in range(W):
        on = S[R_LST, lane] == PENDING
        k = S[R_K, lane] if on else 0.0
        w = 1.0 / (1.0 + k)
        kw = k * w if k < 1.0 else 1.0 / (1.0 + 1.0 / k)
        if k == np.inf:
            w, kw = 0.0, 1.0
        S[R_W, lane] = w
        S[R_W + 1, lane] = kw
        e0, e1, e2 = S[R_ETR, lane], S[R_ETR + 1, lane], S[R_ETR + 2, lane]
        d0 = e0 * Q_DEV[0, 0] + e1 * Q_DEV[1, 0] + e2 * Q_DEV[2, 0]
        d1 = e0 * Q_DEV[0, 1] + e1 * Q_DEV[1, 1] + e2 * Q_DEV[2, 1]
        den = 1.0 + 2.0 * k
        d0 = d0 / den
        d1 = d1 / den
        finite = np.isfinite(d0) and np.isfinite(d1)
        S[R_D, lane] = d0 if finite else 0.0
        S[R_D + 1, lane] = d1 if finite else 0.0
        S[R_LAST, lane] = np.inf
        # old + (new - old) * 1 or 0, exact for these small integers: a select that stores
        # back what it read becomes a masked store (slow)
        S[R_LST, lane] += (NOT_CONVERGED - S[R_LST, lane]) * on
        for a in range(3):
            S[R_EMF + a, lane] = 0.0
        for a in range(4):
            S[R_INV + a, lane] = 0.0
        running += on
    return running


@inline_jit
def _newton_iteration(S, tol, blocks):
    """``branch_update._newton_iteration`` at every running lane, from the Newton block
    blocks[0] into blocks[1] (a lane that is not running copied as it is: a select whose
    value goes to another row is a blend, one that stores back what it read a masked
    store); returns how many converged."""
    step_tol, max_step = tol[0], tol[1]
    src, dst = blocks
    for lane in range(W):
        d0, d1 = S[src + N_D, lane], S[src + N_D + 1, lane]
        run = S[src + N_LST, lane] == NOT_CONVERGED
        for a in range(3):
            e = d0 * Q_DEV[a, 0] + d1 * Q_DEV[a, 1]
            S[R_E + a, lane] = e
            em = lane_math.expm1(2.0 * e)
            S[R_EM + a, lane] = em if run else 0.0
    done = 0
    for lane in range(W):
        run = S[src + N_LST, lane] == NOT_CONVERGED
        w, kw = S[R_W, lane], S[R_W + 1, lane]
        em0, em1, em2 = S[R_EM, lane], S[R_EM + 1, lane], S[R_EM + 2, lane]
        z0, z1, z2 = 1.0 + em0, 1.0 + em1, 1.0 + em2
        mean = (em0 + em1 + em2) / 3.0
        r0 = 0.0
        r1 = 0.0
        for a in range(3):
            em_a = S[R_EM + a, lane]
            ra = w * (S[R_E + a, lane] - S[R_ETR + a, lane]) + kw * (em_a - mean)
            r0 += ra * Q_DEV[a, 0]
            r1 += ra * Q_DEV[a, 1]
        i00, i01, i10, i11 = _jac_inv(z0, z1, z2, w, kw)
        delta0 = -(i00 * r0 + i01 * r1)
        delta1 = -(i10 * r0 + i11 * r1)
        biggest = max(abs(delta0), abs(delta1))
        big = biggest > max_step
        scale = max_step / biggest
        delta0 = delta0 * scale if big else delta0
        delta1 = delta1 * scale if big else delta1
        converged = run and not (biggest > step_tol)
        dq0 = delta0 * Q_DEV[0, 0] + delta1 * Q_DEV[0, 1]
        dq1 = delta0 * Q_DEV[1, 0] + delta1 * Q_DEV[1, 1]
        dq2 = delta0 * Q_DEV[2, 0] + delta1 * Q_DEV[2, 1]
        f0 = em0 + 2.0 * z0 * dq0
        f1 = em1 + 2.0 * z1 * dq1
        f2 = em2 + 2.0 * z2 * dq2
        d_old0, d_old1 = S[src + N_D, lane], S[src + N_D + 1, lane]
        S[dst + N_D, lane] = d_old0 + delta0 if run else d_old0
        S[dst + N_D + 1, lane] = d_old1 + delta1 if run else d_old1
        S[dst + N_LAST, lane] = biggest if run else S[src + N_LAST, lane]
        S[dst + N_EMF, lane] = f0 if converged else S[src + N_EMF, lane]
        S[dst + N_EMF + 1, lane] = f1 if converged else S[src + N_EMF + 1, lane]
        S[dst + N_EMF + 2, lane] = f2 if converged else S[src + N_EMF + 2, lane]
        S[dst + N_LST, lane] = OK if converged else S[src + N_LST, lane]
        done += converged
    return done


@inline_jit
def return_map(S, tol):
    """``branch_update.return_map_lanes`` of the pending lanes: each iterates until *its*
    update is below the step tolerance (a converged lane is left as it is), NOT_CONVERGED
    after the iteration limit; the last update size in LAST. The iterations go from one
    Newton block to the other and back, the result copied to NEWTON0 if it ends in
    NEWTON1."""
    left = _start_return_map(S)
    in_first = True
    for it in range(0, tol[2], 2):
        if left == 0:
            break
        left -= _newton_iteration(S, tol, (R_NEWTON0, R_NEWTON1))
        in_first = False
        if left == 0 or it + 1 >= tol[2]:
            break
        left -= _newton_iteration(S, tol, (R_NEWTON1, R_NEWTON0))
        in_first = True
    if not in_first:
        for r in range(11):
            for lane in range(W):
                S[R_NEWTON0 + r, lane] = S[R_NEWTON1 + r, lane]
    # The inverse Jacobian at the solution once, from the carried exp(2e) - 1 (EMF), and
    # not in every iteration for the lanes that converge in it: the same operations on the
    # same values, so the same numbers. 0 at the other lanes, as the start set it.
    for lane in range(W):
        ok = S[R_LST, lane] == OK
        w, kw = S[R_W, lane], S[R_W + 1, lane]
        j = _jac_inv(
            1.0 + S[R_EMF, lane], 1.0 + S[R_EMF + 1, lane], 1.0 + S[R_EMF + 2, lane], w, kw
        )
        for a in range(4):
            S[R_INV + a, lane] = j[a] if ok else 0.0


@inline_jit
def branch_results(S, G):
    """``branch_update.branch_result`` and ``add_principal`` at the lanes that converged:
    principal stresses TP, new state NCV, the stress added to the TAU rows."""
    for lane in range(W):
        S[R_VOL, lane] = lane_math.exp(2.0 * S[R_MEAN, lane])
    for lane in range(W):
        keep = 1.0 if S[R_LST, lane] == OK else 0.0  # see _accumulate
        em0, em1, em2 = S[R_EMF, lane], S[R_EMF + 1, lane], S[R_EMF + 2, lane]
        emean = (em0 + em1 + em2) / 3.0
        vol = S[R_VOL, lane]
        for a in range(3):
            S[R_TP + a, lane] = (S[R_EMF + a, lane] - emean) * G
            for r in range(3):
                S[R_FA + 3 * r + a, lane] = (
                    S[R_FI + 3 * r, lane] * S[R_V + a, lane]
                    + S[R_FI + 3 * r + 1, lane] * S[R_V + 3 + a, lane]
                    + S[R_FI + 3 * r + 2, lane] * S[R_V + 6 + a, lane]
                )
        for r in range(3):
            for s in range(r, 3):
                v = 0.0
                for a in range(3):
                    fa_r = S[R_FA + 3 * r + a, lane]
                    fa_s = S[R_FA + 3 * s + a, lane]
                    v += (1.0 + S[R_EMF + a, lane]) * vol * fa_r * fa_s
                S[R_NCV + 3 * r + s, lane] = v
                S[R_NCV + 3 * s + r, lane] = v
        for r in range(3):
            for s in range(3):
                v = S[R_V + 3 * r, lane] * S[R_TP, lane] * S[R_V + 3 * s, lane]
                v += S[R_V + 3 * r + 1, lane] * S[R_TP + 1, lane] * S[R_V + 3 * s + 1, lane]
                v += S[R_V + 3 * r + 2, lane] * S[R_TP + 2, lane] * S[R_V + 3 * s + 2, lane]
                S[R_TAU + 3 * r + s, lane] += v * keep


@inline_jit
def _tangent_factors(S, G):
    """c_ab of ``spectral_tangent`` (from M = Q inv Q^T) into C and the dyads n_b n_b into
    NN, at every lane."""
    for lane in range(W):
        i00, i01 = S[R_INV, lane], S[R_INV + 1, lane]
        i10, i11 = S[R_INV + 2, lane], S[R_INV + 3, lane]
        for a in range(3):
            for b in range(3):
                S[R_MQ + 3 * a + b, lane] = Q_DEV[a, 0] * (
                    i00 * Q_DEV[b, 0] + i01 * Q_DEV[b, 1]
                ) + Q_DEV[a, 1] * (i10 * Q_DEV[b, 0] + i11 * Q_DEV[b, 1])
        gw = 2.0 * G * S[R_W, lane]
        for b in range(3):
            zm = (
                (1.0 + S[R_EMF, lane]) * S[R_MQ + b, lane]
                + (1.0 + S[R_EMF + 1, lane]) * S[R_MQ + 3 + b, lane]
                + (1.0 + S[R_EMF + 2, lane]) * S[R_MQ + 6 + b, lane]
            ) / 3.0
            for a in range(3):
                mq = S[R_MQ + 3 * a + b, lane]
                S[R_C + 3 * a + b, lane] = gw * ((1.0 + S[R_EMF + a, lane]) * mq - zm)
    for lane in range(W):
        for b in range(3):
            for kk in range(3):
                for m in range(3):
                    nk = S[R_V + 3 * kk + b, lane]
                    S[R_NN + 9 * b + 3 * kk + m, lane] = nk * S[R_V + 3 * m + b, lane]


@inline_jit
def _diagonal_term(S, a):
    """The rank-one factors of diagonal term a: N_aa (x) sum_b c_ab N_bb."""
    for lane in range(W):
        for s in range(6):
            S[R_LEFT + 6 * a + s, lane] = S[R_NN + 9 * a + 3 * SYM_I[s] + SYM_M[s], lane]
        for t in range(9):
            S[R_RIGHT + 9 * a + t, lane] = (
                S[R_C + 3 * a, lane] * S[R_NN + t, lane]
                + S[R_C + 3 * a + 1, lane] * S[R_NN + 9 + t, lane]
                + S[R_C + 3 * a + 2, lane] * S[R_NN + 18 + t, lane]
            )


@inline_jit
def _pair_term(S, pq, eq_rtol):
    """The rank-one factors of pair term pq = (a, b): theta_ab (N_ab + N_ba) (x) (x_b N_ab
    + x_a N_ba), theta by the equal-eigenvalue limit where the gap is below eq_rtol."""
    a = PAIRS[pq, 0]
    b = PAIRS[pq, 1]
    r = 3 + pq
    for lane in range(W):
        xa = S[X_ROW[a], lane]
        xb = S[X_ROW[b], lane]
        gap = xa - xb
        c_aa, c_bb = S[R_C + 4 * a, lane], S[R_C + 4 * b, lane]
        c_ab, c_ba = S[R_C + 3 * a + b, lane], S[R_C + 3 * b + a, lane]
        limit = 0.5 * (
            c_aa / (2.0 * xa) + c_bb / (2.0 * xb) - c_ab / (2.0 * xb) - c_ba / (2.0 * xa)
        )
        divided = (S[R_TP + a, lane] - S[R_TP + b, lane]) / gap
        theta = limit if abs(gap) <= eq_rtol * max(xa, xb) else divided
        for s in range(6):
            i = SYM_I[s]
            m = SYM_M[s]
            S[R_LEFT + 6 * r + s, lane] = theta * (
                S[R_V + 3 * i + a, lane] * S[R_V + 3 * m + b, lane]
                + S[R_V + 3 * i + b, lane] * S[R_V + 3 * m + a, lane]
            )
        for kk in range(3):
            for m in range(3):
                S[R_RIGHT + 9 * r + 3 * kk + m, lane] = (
                    xb * S[R_V + 3 * kk + a, lane] * S[R_V + 3 * m + b, lane]
                    + xa * S[R_V + 3 * kk + b, lane] * S[R_V + 3 * m + a, lane]
                )


@inline_jit
def _accumulate(S, s):
    """Row s of A6 += the six rank-one terms LEFT_r[s] RIGHT_r at the lanes that
    converged."""
    for lane in range(W):
        # v * 0.0 at a lane that is not OK instead of a select, which LLVM turns into masked
        # loads and stores of every operand (slow): exact, since a sum that starts at 0.0
        # is never -0.0, so adding +-0.0 leaves it as it is, and v is finite there (an
        # inactive lane holds the identity and zeros; a failed lane's point is not output)
        keep = 1.0 if S[R_LST, lane] == OK else 0.0
        for t in range(9):
            row = R_A6 + 9 * s + t
            v = (
                S[R_LEFT + s, lane] * S[R_RIGHT + t, lane]
                + S[R_LEFT + 6 + s, lane] * S[R_RIGHT + 9 + t, lane]
                + S[R_LEFT + 12 + s, lane] * S[R_RIGHT + 18 + t, lane]
                + S[R_LEFT + 18 + s, lane] * S[R_RIGHT + 27 + t, lane]
                + S[R_LEFT + 24 + s, lane] * S[R_RIGHT + 36 + t, lane]
                + S[R_LEFT + 30 + s, lane] * S[R_RIGHT + 45 + t, lane]
            )
            S[row, lane] += v * keep


@inline_jit
def tangents(S, G, eq_rtol):
    """``spatial_tangent.spectral_tangent`` of the branch at the lanes that converged,
    added to the A6 rows (the six rank-one terms built first, then added in one pass).

    Every loop over the lanes has its other indices unrolled to constants (one call per
    term and per row of A6): with a row index that is a loop variable, LLVM cannot tell
    that the rows written and read are disjoint and leaves the lanes unpacked."""
    _tangent_factors(S, G)
    _diagonal_term(S, 0)
    _diagonal_term(S, 1)
    _diagonal_term(S, 2)
    _pair_term(S, 0, eq_rtol)
    _pair_term(S, 1, eq_rtol)
    _pair_term(S, 2, eq_rtol)
    _accumulate(S, 0)
    _accumulate(S, 1)
    _accumulate(S, 2)
    _accumulate(S, 3)
    _accumulate(S, 4)
    _accumulate(S, 5)


@inline_jit
def close_stresses(S, kappa, volumetric):
    """``kernel._close_point`` without the tangent at every lane: the elastic sum pushed
    forward (B), its deviator and the volumetric pressure added to TAU, P = tau F^-T;
    BAD = 1 at a lane whose elastic sum is not positive definite (a failure of its point,
    kept by the caller)."""
    for lane in range(W):
        for i in range(3):
            for j in range(3):
                S[R_FA + 3 * i + j, lane] = (
                    S[R_F + 3 * i, lane] * S[R_CSUM + j, lane]
                    + S[R_F + 3 * i + 1, lane] * S[R_CSUM + 3 + j, lane]
                    + S[R_F + 3 * i + 2, lane] * S[R_CSUM + 6 + j, lane]
                )
    for lane in range(W):
        scale = S[R_ISO, lane]
        for i in range(3):
            for j in range(i, 3):
                v = (
                    0.5
                    * scale
                    * (
                        S[R_FA + 3 * i, lane] * S[R_F + 3 * j, lane]
                        + S[R_FA + 3 * i + 1, lane] * S[R_F + 3 * j + 1, lane]
                        + S[R_FA + 3 * i + 2, lane] * S[R_F + 3 * j + 2, lane]
                        + S[R_FA + 3 * j, lane] * S[R_F + 3 * i, lane]
                        + S[R_FA + 3 * j + 1, lane] * S[R_F + 3 * i + 1, lane]
                        + S[R_FA + 3 * j + 2, lane] * S[R_F + 3 * i + 2, lane]
                    )
                )
                S[R_B + 3 * i + j, lane] = v
                S[R_B + 3 * j + i, lane] = v
    for lane in range(W):
        b00, b01, b02 = S[R_B, lane], S[R_B + 1, lane], S[R_B + 2, lane]
        b10, b11, b12 = S[R_B + 3, lane], S[R_B + 4, lane], S[R_B + 5, lane]
        b20, b21, b22 = S[R_B + 6, lane], S[R_B + 7, lane], S[R_B + 8, lane]
        minor2 = b00 * b11 - b01 * b10
        det = (
            b00 * (b11 * b22 - b12 * b21)
            - b01 * (b10 * b22 - b12 * b20)
            + b02 * (b10 * b21 - b11 * b20)
        )
        definite = b00 > 0.0 and minor2 > 0.0 and det > 0.0
        S[R_BAD, lane] = 0.0 if definite or (b00 == 0.0 and b11 == 0.0) else 1.0
        third = (b00 + b11 + b22) / 3.0
        Jp = S[R_J, lane]
        # + 0.0 without the volumetric part rather than a select (a masked store): exact,
        # since tau + dev(b) is never -0.0 (a sum from 0.0, with a non-zero or +0.0 term)
        pv = 0.5 * kappa * (Jp * Jp - 1.0) if volumetric else 0.0
        for i in range(3):
            for j in range(3):
                b = S[R_B + 3 * i + j, lane]
                v = S[R_TAU + 3 * i + j, lane] + (b - third if i == j else b)
                if i == j:
                    v += pv
                S[R_TAU + 3 * i + j, lane] = v
        for r in range(3):
            for c in range(3):
                S[R_P + 3 * r + c, lane] = (
                    S[R_TAU + 3 * r, lane] * S[R_FI + 3 * c, lane]
                    + S[R_TAU + 3 * r + 1, lane] * S[R_FI + 3 * c + 1, lane]
                    + S[R_TAU + 3 * r + 2, lane] * S[R_FI + 3 * c + 2, lane]
                )


@inline_jit
def _full_tangent(S, i, m):
    """Row (i, m) of the spatial tangent with the elastic sum, volumetric and geometric
    terms (``spatial_tangent.pull_back``'s ``full``) into FULL."""
    dim = 1.0 if i == m else 0.0
    sym = R_A6 + 9 * SYM[i, m]
    for lane in range(W):
        trb = S[R_B, lane] + S[R_B + 4, lane] + S[R_B + 8, lane]
        kj2 = S[R_KJ2, lane]
        for kk in range(3):
            for nn in range(3):
                dkn = 1.0 if kk == nn else 0.0
                v = S[sym + 3 * kk + nn, lane]
                if i == kk:
                    v += S[R_B + 3 * m + nn, lane]
                if m == kk:
                    v += S[R_B + 3 * nn + i, lane] - S[R_TAU + 3 * i + nn, lane]
                v -= 2.0 / 3.0 * (S[R_B + 3 * i + m, lane] * dkn + dim * S[R_B + 3 * nn + kk, lane])
                v += (2.0 / 9.0 * trb + kj2) * dim * dkn
                S[R_FULL + 27 * i + 9 * m + 3 * kk + nn, lane] = v


@inline_jit
def _half_pull(S, i):
    """half[i, J, k, n] = sum_m full[i, m, k, n] F^-1_Jm (``pull_back``)."""
    for lane in range(W):
        for jj in range(3):
            for kn in range(9):
                h = 0.0
                for m in range(3):
                    h += S[R_FULL + 27 * i + 9 * m + kn, lane] * S[R_FI + 3 * jj + m, lane]
                S[R_HALF + 27 * i + 9 * jj + kn, lane] = h


@inline_jit
def _last_pull(S, i):
    """A[i, J, k, L] = sum_n half[i, J, k, n] F^-1_Ln into the FULL rows."""
    for lane in range(W):
        for jk in range(9):
            row = R_HALF + 27 * i + 3 * jk
            for ll in range(3):
                S[R_FULL + 27 * i + 3 * jk + ll, lane] = (
                    S[row, lane] * S[R_FI + 3 * ll, lane]
                    + S[row + 1, lane] * S[R_FI + 3 * ll + 1, lane]
                    + S[row + 2, lane] * S[R_FI + 3 * ll + 2, lane]
                )


@inline_jit
def pull_backs(S):
    """``spatial_tangent.pull_back`` at every lane (after :func:`close_stresses`): A of
    each lane in the 81 FULL rows, in C order."""
    _full_tangent(S, 0, 0)
    _full_tangent(S, 0, 1)
    _full_tangent(S, 0, 2)
    _full_tangent(S, 1, 0)
    _full_tangent(S, 1, 1)
    _full_tangent(S, 1, 2)
    _full_tangent(S, 2, 0)
    _full_tangent(S, 2, 1)
    _full_tangent(S, 2, 2)
    _half_pull(S, 0)
    _half_pull(S, 1)
    _half_pull(S, 2)
    _last_pull(S, 0)
    _last_pull(S, 1)
    _last_pull(S, 2)
