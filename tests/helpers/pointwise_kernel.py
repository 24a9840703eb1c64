"""The material kernel's point loop as it was before the lanes (``mechanics.lanes``): one
point at a time, the active branches of a point in lockstep. Kept as the independent
compiled route that ``tests/test_lanes.py`` compares the lane kernel with, bitwise: both
do the same arithmetic per branch-point in the same order, one on scalars and one on
rows of W lanes.
"""

from __future__ import annotations

import numpy as np

from smpvisco.mechanics.branch_update import (
    NON_POSITIVE_J,
    NOT_CONVERGED,
    NOT_POSITIVE_DEFINITE,
    OK,
    add_principal,
    branch_result,
    relaxed_state,
    return_map_lanes,
    trial_strains,
)
from smpvisco.mechanics.jit import inline_jit, loop_jit, piece
from smpvisco.mechanics.spatial_tangent import pull_back, spectral_tangent
from smpvisco.mechanics.tensor3 import (
    add_dev,
    inverse_and_det,
    jacobi_lanes,
    positive_definite,
    push_forward,
)

# Doubles of _buffers: point 90, branch kinematics 33, spectral results 13, scratch 168
# (90 of them the tangent's rank-one factors), pull-back 162.
BUFFER_SIZE = 466
# Doubles of _lane_buffers per branch: trial tensor 9, eigenvalues 3, eigenvectors 9, the
# Jacobi flag, k, the branch index, trial strains 3, mean log strain, and the return map's
# 22 (e, expm1(2e), z, dq 3 each, the inverse Jacobian 4, d 2, (w, kw), last update, status).
LANE_SIZE = 50


@inline_jit
def store_size(n_branches):
    """Doubles of the work store of one point range with n_branches Maxwell branches."""
    return BUFFER_SIZE + LANE_SIZE * n_branches


@inline_jit
def _buffers(store):
    """Work arrays of one point carved out of ``store`` (BUFFER_SIZE doubles, allocated once
    per point range: a heap allocation per branch would cost more than its arithmetic):
    (point, branch work, pull-back scratch).

    The pieces are views without a memory owner (``numba.carray`` on store's data), so that
    binding and passing them costs no atomic reference-count update: with arrays of their
    own, those updates took about half of the material update's time (several per array
    per branch, the work buffers travelling in tuples). ``store`` must outlive them: it is
    an argument of the function that uses them (:func:`_evaluate_range`).
    """
    point = (
        piece(store, 0, (3, 3)),
        piece(store, 9, (3, 3)),
        piece(store, 18, (3, 3)),
        piece(store, 27, (6, 9)),
        piece(store, 81, (3, 3)),
    )
    kin = (
        piece(store, 90, (3, 3)),
        piece(store, 99, (3,)),
        piece(store, 102, (3, 3)),
        piece(store, 111, (3, 3)),
        piece(store, 120, (3,)),
    )
    spec = (
        piece(store, 123, (3,)),
        piece(store, 126, (3,)),
        piece(store, 129, (2, 2)),
        piece(store, 133, (3,)),
    )
    scratch = (
        piece(store, 136, (3,)),
        piece(store, 139, (3,)),
        piece(store, 142, (3,)),
        piece(store, 145, (9,)),
        piece(store, 154, (3, 3)),
        piece(store, 163, (3, 3)),
        piece(store, 172, (6,)),
        piece(store, 178, (9,)),
        piece(store, 187, (3, 9)),
        piece(store, 214, (6, 6)),
        piece(store, 250, (6, 9)),
    )
    pull = (piece(store, 304, (3, 3, 3, 3)), piece(store, 385, (3, 3, 3, 3)))
    return point, (kin, spec, scratch), pull


@inline_jit
def _close_point(Fp, tau, coef, point, outputs, scratch):
    """Elastic sum, volumetric part, P and the pulled-back tangent of one point; False if
    the elastic sum is not positive definite. coef = (J, kappa, volumetric, tangent),
    point = (F^-1, elastic sum C, its push-forward B, a6, relaxed state), outputs = (P row, A row,
    pull-back scratch)."""
    Jp, kappa, volumetric, tangent = coef
    Finv, csum, bsum, a6, _ = point
    P, A, pull = outputs
    push_forward(Fp, csum, 1.0 / np.cbrt(Jp * Jp), bsum, scratch)
    if not positive_definite(bsum) and (bsum[0, 0] != 0.0 or bsum[1, 1] != 0.0):
        return False
    add_dev(bsum, tau, True)
    if volumetric:
        pv = 0.5 * kappa * (Jp * Jp - 1.0)
        for r in range(3):
            tau[r, r] += pv
    for r in range(3):
        for s in range(3):
            P[r, s] = tau[r, 0] * Finv[s, 0] + tau[r, 1] * Finv[s, 1] + tau[r, 2] * Finv[s, 2]
    if tangent:
        kj2 = kappa * Jp * Jp if volumetric else 0.0
        pull_back(a6, bsum, tau, Finv, kj2, (A, pull[0], pull[1]))
    return True


@inline_jit
def _lane_buffers(store, n_branches):
    """Per-branch work arrays for the active branches of one point, after the BUFFER_SIZE
    doubles of :func:`_buffers` in ``store`` (LANE_SIZE doubles per branch, owner-less
    views as there), N = n_branches: (eigen-decomposition (trial tensors (N, 3, 3),
    eigenvalues (N, 3), eigenvectors (N, 3, 3), Jacobi flags), sorting (k, branch index),
    return map (trial strains (N, 3), mean log strains, the lanes of
    ``branch_update.return_map_lanes``))."""
    nb = n_branches
    at = BUFFER_SIZE
    eig = (
        piece(store, at, (nb, 3, 3)),
        piece(store, at + 9 * nb, (nb, 3)),
        piece(store, at + 12 * nb, (nb, 3, 3)),
        piece(store, at + 21 * nb, (nb,)),
    )
    at += 22 * nb
    sort = (piece(store, at, (nb,)), piece(store, at + nb, (nb,)))
    at += 2 * nb
    strains = (piece(store, at, (nb, 3)), piece(store, at + 3 * nb, (nb,)))
    at += 4 * nb
    newton = (
        piece(store, at, (nb, 3)),
        piece(store, at + 3 * nb, (nb, 3)),
        piece(store, at + 6 * nb, (nb, 3)),
        piece(store, at + 9 * nb, (nb, 2, 2)),
        piece(store, at + 13 * nb, (nb, 3)),
        piece(store, at + 16 * nb, (nb, 2)),
        piece(store, at + 18 * nb, (nb, 2)),
        piece(store, at + 20 * nb, (nb,)),
        piece(store, at + 21 * nb, (nb,)),
    )
    return eig, sort, (strains[0], strains[1], newton)


@inline_jit
def _sort_branches(at, inputs, params, flags, outputs, buffers):
    """First pass over the branches of one point (at = (p, J^(-2/3))): a frozen branch into
    the elastic sum, a relaxed one to the relaxed state, an active one's trial tensor,
    k and index into the next lane. Returns the number of active branches."""
    p, iso = at
    F, Cv, dt = inputs
    G_all, tau_r = params[0], params[1]
    k_frozen, k_relaxed = params[4][1], params[4][2]
    branch_stress = flags[2]
    Cv_new, tau_br = outputs[3], outputs[4]
    point, work, _, lanes = buffers
    Finv, csum, relaxed_cv = point[0], point[1], point[4]
    b, f, fc = work[0][0], work[0][3], work[2][4]
    trial = lanes[0][0]
    lane_k, lane_branch = lanes[1]
    Fp = F[p]
    for r in range(3):
        for s in range(3):
            csum[r, s] = G_all[0] if r == s else 0.0
    relaxed_done = False  # the relaxed state J^(2/3) C^-1 is the same for all branches
    active = 0
    for i in range(tau_r.shape[0]):
        k = dt[p] / (2.0 * tau_r[i])
        G = G_all[i + 1]
        if k <= k_frozen:  # elastic over the step: into the elastic sum
            for r in range(3):
                for s in range(3):
                    csum[r, s] += G * Cv[p, i, r, s]
                    Cv_new[p, i, r, s] = Cv[p, i, r, s]
            if branch_stress:
                push_forward(Fp, Cv[p, i], G * iso, b, fc)
                add_dev(b, tau_br[p, i], False)
        elif k > k_relaxed:  # fully relaxed: no stress
            if not relaxed_done:
                relaxed_state(Finv, iso, relaxed_cv)
                relaxed_done = True
            for r in range(3):
                for s in range(3):
                    Cv_new[p, i, r, s] = relaxed_cv[r, s]
            if branch_stress:
                tau_br[p, i] = 0.0
        else:
            for r in range(3):  # the state in, entry by entry (no view of Cv)
                for s in range(3):
                    f[r, s] = Cv[p, i, r, s]
            push_forward(Fp, f, 1.0, trial[active], fc)
            lane_k[active] = k
            lane_branch[active] = i
            active += 1
    return active


@loop_jit
def _evaluate_range(points, inputs, params, flags, outputs, store):
    """The points points[0] <= p < points[1] of :func:`evaluate_points`, in order, with the
    work buffers in ``store`` (:func:`store_size` doubles); returns as there.

    Each point writes only its own rows of the outputs, so points are independent: the
    serial and the parallel loop give bitwise the same results. Two passes over the
    branches of a point: the first sorts them (:func:`_sort_branches`); the active ones
    are then taken together, stage by stage: their trial tensors diagonalised
    (``tensor3.jacobi_lanes``), their trial strains, their return maps
    (``branch_update.return_map_lanes``), each stage in lockstep so that the dependent
    chains of different branches overlap. The second pass adds each active branch's
    stress and tangent in branch order, so every sum is taken in the order of a loop
    that updates one branch after the other.

    The point's body is written out here rather than in an inlined helper: numba copies
    an inlined function's IR block by block, a cost that grows with the square of its
    size, and for the whole point that copy dominated the compilation.
    """
    F = inputs[0]
    G_all, tau_r, kappa, tol, limits = params
    volumetric, tangent, branch_stress = flags
    P, A, tau_tot, Cv_new, tau_br, J = outputs
    point, work, pull = _buffers(store)
    lanes = _lane_buffers(store, tau_r.shape[0])
    buffers = (point, work, pull, lanes)
    Finv, a6 = point[0], point[3]
    scratch = work[2]
    f, tau_p = work[0][3], work[1][3]
    (trial, x, n, lane_flags), (lane_k, lane_branch), (e_tr, mean, newton) = lanes
    em, inv, wk, last, status = newton[1], newton[3], newton[6], newton[7], newton[8]
    for p in range(points[0], points[1]):
        # The rows of point p are bound once per point, not per branch: each view of an
        # argument array increfs and decrefs its owner, an atomic operation each. The
        # branch rows are read and written entry by entry for the same reason.
        Fp = F[p]
        tau_p_tot = tau_tot[p]
        Jp = inverse_and_det(Fp, Finv)
        J[p] = Jp
        if not (Jp > 0.0):
            return NON_POSITIVE_J, p, Jp
        tau_p_tot[:, :] = 0.0
        a6[:, :] = 0.0
        iso = 1.0 / np.cbrt(Jp * Jp)
        active = _sort_branches((p, iso), inputs, params, flags, outputs, buffers)
        jacobi_lanes(trial, x, n, active, lane_flags)
        for j in range(active):
            status[j], mean[j] = trial_strains(x[j], e_tr[j])
        return_map_lanes(e_tr, lane_k, tol, newton, active)
        for j in range(active):
            if status[j] != OK:
                return int(status[j]), p, last[j] if status[j] == NOT_CONVERGED else 0.0
            i = int(lane_branch[j])
            G = G_all[i + 1]
            branch_result((x[j], n[j], mean[j]), em[j], G, Finv, (tau_p, f), scratch[5])
            for r in range(3):
                for s in range(3):
                    Cv_new[p, i, r, s] = f[r, s]
            add_principal(n[j], tau_p, tau_p_tot, (tau_br, p, i), branch_stress)
            if tangent:
                spec = (em[j], tau_p, inv[j])
                spectral_tangent(x[j], n[j], spec, (G, wk[j, 0], limits[0]), a6, scratch)
        coef = (Jp, kappa, volumetric, tangent)
        if not _close_point(Fp, tau_p_tot, coef, point, (P[p], A[p], pull), scratch[4]):
            return NOT_POSITIVE_DEFINITE, p, 0.0
    return OK, -1, 0.0


@loop_jit
def evaluate_points(inputs, params, flags, outputs):
    """Material response at n points (point-first arrays), the compiled route.

    inputs = (F (n, 3, 3), Cv (n, N, 3, 3), dt (n,)); params = (G_all (N+1,) with G_eq
    first, tau (N,), kappa, (step tolerance, step limit, iteration limit), (equal-eigenvalue
    tolerance, k_frozen, k_relaxed)); flags = (volumetric, tangent, branch stresses);
    outputs = (P (n, 3, 3), A (n, 3, 3, 3, 3) or unused when no tangent, Kirchhoff
    (n, 3, 3), new state (n, N, 3, 3), branch Kirchhoff (n, N, 3, 3) or unused, J (n,)).

    A branch with k = dt / (2 tau) <= k_frozen is elastic over the step (state unchanged,
    stress of b_e = b_e^tr); k > k_relaxed fully relaxed (no stress, C_v^-1 = J^(2/3) C^-1).
    k_frozen = 0 and k_relaxed = inf give the exact update; the FE's branch pruning passes
    its own limits. The elastic branches are summed as G_i J^(-2/3) F C_v,i^-1 F^T.

    Returns (status, point, value): status OK or one of the error codes, the first failing
    point and, for NOT_CONVERGED, the last local-Newton update there.
    """
    n_pts = inputs[0].shape[0]
    store = np.empty(store_size(params[1].shape[0]))
    # np.int64(0), not the literal 0: the parallel route passes (int64, int64), and a tuple
    # holding Literal[int](0) would make numba compile _evaluate_range a second time (~40 s).
    points = (np.int64(0), n_pts)
    return _evaluate_range(points, inputs, params, flags, outputs, store)
