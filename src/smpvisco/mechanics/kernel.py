"""Compiled (numba) point loop of the viscoelastic material: update, stress and tangent.

The same model and integrator as :mod:`smpvisco.mechanics.material` (whose NumPy route,
:mod:`smpvisco.mechanics.material_reference`, stays the reference), written as a loop over
groups of points x branches, so that nothing is done for a point that does not need it:

- a branch with k = 0 (the equilibrium branch, and every branch in a step with
  dt_reduced = 0) is elastic: its stress G dev(b_bar) and its tangent are linear in
  G b_bar, so all of them are summed into one tensor and closed formulas are used, with no
  eigen-decomposition and no state change (the spectral route returns C_v^-1 with
  round-off only);
- every other branch takes the return map of :mod:`smpvisco.mechanics.branch_update`;
- the tangent (:mod:`smpvisco.mechanics.spatial_tangent`) is accumulated in spatial form
  over the branches and pulled back once per point; it is not computed at all when it is
  not asked for.

The points go through in groups of ``lanes.W``, one point per lane: for each branch, the
lanes at which it is active take every stage of the update together in packed (SIMD)
arithmetic (:mod:`smpvisco.mechanics.lanes`), each lane doing the operations of the
one-branch helpers in their order, so the results are bitwise those of a loop over one
point and one branch at a time (``tests/test_lanes.py``). Why: one branch-point is a chain
of dependent divisions, square roots and multiply-adds that a scalar loop cannot overlap.

The points are independent: :func:`evaluate_points_threaded` shares them over numba's
threads with bitwise the results of the serial loop. Compilation and its on-disk cache:
:mod:`smpvisco.mechanics.jit`; :func:`warm_up` compiles or loads the kernel and returns
the seconds spent. The work arrays are owner-less views of one store (``_buffers``,
``lanes.rows``), since numba updates an array's reference count atomically each time it
is bound or passed.

Length: one compiled loop and the group stages it inlines (start, sort, frozen sum, finish,
close), which share the work store's layout; the threaded and serial drivers and the
warm-up sit beside it because they call that loop with the same arguments.
"""

from __future__ import annotations

import os
import threading
import time

# An OpenMP thread that has finished its share of the points sleeps instead of spinning
# until the next launch (read by the OpenMP runtime when numba first loads its omp layer,
# at the first threaded call; a user's own setting is kept): between two launches the
# serial assembly and solve run for longer than the launch itself, and a spinning thread
# burns a core that another job or test worker could use (benchmarks/bench_membrane.py
# --protocol --threads 1 2 prints the CPU time beside the wall time).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
import numpy as np  # noqa: E402

from smpvisco.mechanics import lanes  # noqa: E402
from smpvisco.mechanics.branch_update import (  # noqa: E402
    NON_POSITIVE_J,
    NOT_CONVERGED,
    NOT_POSITIVE_DEFINITE,
    OK,
)
from smpvisco.mechanics.jit import cached_njit, inline_jit, loop_jit, piece  # noqa: E402
from smpvisco.mechanics.tensor3 import (  # noqa: E402
    add_dev,
    inverse_and_det,
    push_forward,
)

# Doubles of _buffers: F^-1 of a point 9, a frozen branch's own stress 18.
BUFFER_SIZE = 27


@inline_jit
def store_size(n_branches):
    """Doubles of the work store of one point range (the same for any n_branches: the
    branches of a group of points are taken one after the other)."""
    return BUFFER_SIZE + lanes.ROWS * lanes.W


@inline_jit
def _buffers(store):
    """Work arrays of one point carved out of ``store`` (BUFFER_SIZE doubles, allocated once
    per point range, before the lanes' rows): (F^-1, (push-forward, its scratch)).

    The pieces are views without a memory owner (``numba.carray`` on store's data), so that
    binding and passing them costs no atomic reference-count update: with arrays of their
    own, those updates took about half of the material update's time. ``store`` must
    outlive them: it is an argument of the function that uses them (:func:`_evaluate_range`).
    """
    return piece(store, 0, (3, 3)), (piece(store, 9, (3, 3)), piece(store, 18, (3, 3)))


@inline_jit
def _fail(S, lane, code, value):
    """Keep the first failure of a lane's point (the one the one-point loop returned)."""
    if S[lanes.R_PST, lane] == OK:
        S[lanes.R_PST, lane] = code
        S[lanes.R_PVAL, lane] = value


@inline_jit
def _start_group(S, group, F, J, moduli, finv):
    """The points p0 <= p < p0 + m (group = (p0, m)) into the lanes: F, F^-1 (J into J[p]),
    J^(-2/3), kappa J^2 (0 without the volumetric part), the elastic sum G_eq I, zero
    stress and tangent; lanes past m get the identity and no point. moduli = (G_eq, kappa
    or 0); finv: 3 x 3 scratch."""
    p0, m = group
    G_eq, kj2 = moduli
    for lane in range(lanes.W):
        Jp = 1.0
        if lane < m:
            p = p0 + lane
            Fp = F[p]
            Jp = inverse_and_det(Fp, finv)
            J[p] = Jp
        for r in range(3):
            for s in range(3):
                eye = 1.0 if r == s else 0.0
                S[lanes.R_F + 3 * r + s, lane] = F[p0 + lane, r, s] if lane < m else eye
                S[lanes.R_FI + 3 * r + s, lane] = finv[r, s] if lane < m else eye
                S[lanes.R_CSUM + 3 * r + s, lane] = G_eq if r == s else 0.0
                S[lanes.R_TAU + 3 * r + s, lane] = 0.0
        for r in range(54):
            S[lanes.R_A6 + r, lane] = 0.0
        S[lanes.R_RELF, lane] = 0.0
        S[lanes.R_PST, lane] = OK
        S[lanes.R_ISO, lane] = 1.0 / np.cbrt(Jp * Jp)
        S[lanes.R_J, lane] = Jp
        S[lanes.R_KJ2, lane] = kj2 * Jp * Jp
        if not (Jp > 0.0):
            _fail(S, lane, NON_POSITIVE_J, Jp)


@inline_jit
def _relaxed_lane(S, lane, cv_new, branch):
    """A fully relaxed branch: C_v^-1 = J^(2/3) C^-1 (``branch_update.relaxed_state``,
    taken once per point) into its new state, branch = (p, i)."""
    p, i = branch
    if S[lanes.R_RELF, lane] == 0.0:
        iso = S[lanes.R_ISO, lane]
        for r in range(3):
            for s in range(3):
                c_rs = (
                    S[lanes.R_FI + 3 * r, lane] * S[lanes.R_FI + 3 * s, lane]
                    + S[lanes.R_FI + 3 * r + 1, lane] * S[lanes.R_FI + 3 * s + 1, lane]
                    + S[lanes.R_FI + 3 * r + 2, lane] * S[lanes.R_FI + 3 * s + 2, lane]
                )
                S[lanes.R_REL + 3 * r + s, lane] = c_rs / iso
        S[lanes.R_RELF, lane] = 1.0
    for r in range(3):
        for s in range(3):
            cv_new[p, i, r, s] = S[lanes.R_REL + 3 * r + s, lane]


@inline_jit
def _frozen_branches(S, group, call, frozen):
    """The branches frozen over the step (k <= k_frozen) at each point of the group, point
    by point (their state read once, summed in registers): G_i C_v,i^-1 added to the
    elastic sum in branch order, the state carried over, and the branch's own stress if
    asked for. call = (inputs, params, flags, outputs); frozen: two 3 x 3 scratch arrays."""
    p0, m = group
    (F, Cv, dt), params, flags, outputs = call
    G_all, tau_r, k_frozen = params[0], params[1], params[4][1]
    Cv_new, tau_br = outputs[3], outputs[4]
    for lane in range(m):
        if S[lanes.R_PST, lane] != OK:
            continue
        p = p0 + lane
        c = (
            S[lanes.R_CSUM, lane],
            S[lanes.R_CSUM + 1, lane],
            S[lanes.R_CSUM + 2, lane],
            S[lanes.R_CSUM + 3, lane],
            S[lanes.R_CSUM + 4, lane],
            S[lanes.R_CSUM + 5, lane],
            S[lanes.R_CSUM + 6, lane],
            S[lanes.R_CSUM + 7, lane],
            S[lanes.R_CSUM + 8, lane],
        )
        for i in range(tau_r.shape[0]):
            if not (dt[p] / (2.0 * tau_r[i]) <= k_frozen):
                continue
            G = G_all[i + 1]
            c = (
                c[0] + G * Cv[p, i, 0, 0],
                c[1] + G * Cv[p, i, 0, 1],
                c[2] + G * Cv[p, i, 0, 2],
                c[3] + G * Cv[p, i, 1, 0],
                c[4] + G * Cv[p, i, 1, 1],
                c[5] + G * Cv[p, i, 1, 2],
                c[6] + G * Cv[p, i, 2, 0],
                c[7] + G * Cv[p, i, 2, 1],
                c[8] + G * Cv[p, i, 2, 2],
            )
            for r in range(9):
                Cv_new[p, i, r // 3, r % 3] = Cv[p, i, r // 3, r % 3]
            if flags[2]:
                push_forward(F[p], Cv[p, i], G * S[lanes.R_ISO, lane], frozen[0], frozen[1])
                add_dev(frozen[0], tau_br[p, i], False)
        for r in range(9):
            S[lanes.R_CSUM + r, lane] = c[r]


@inline_jit
def _sort_lanes(S, at, inputs, params, outputs):
    """Branch i at the group's points (at = (p0, m, i, branch stresses)): a relaxed branch
    to the relaxed state, an active one's state and k into its lane (status PENDING, else
    INACTIVE; a frozen one is in the elastic sum already). Returns the number of active
    lanes."""
    p0, m, i, branch_stress = at
    Cv, dt = inputs[1], inputs[2]
    tau_r = params[1]
    k_frozen, k_relaxed = params[4][1], params[4][2]
    Cv_new, tau_br = outputs[3], outputs[4]
    active = 0
    for lane in range(lanes.W):
        S[lanes.R_LST, lane] = lanes.INACTIVE
        if lane >= m or S[lanes.R_PST, lane] != OK:
            continue
        p = p0 + lane
        k = dt[p] / (2.0 * tau_r[i])
        if k <= k_frozen:  # in the elastic sum already (_frozen_branches)
            continue
        elif k > k_relaxed:  # fully relaxed: no stress
            _relaxed_lane(S, lane, Cv_new, (p, i))
            if branch_stress:
                tau_br[p, i] = 0.0
        else:
            for r in range(9):  # the state in, entry by entry (no view of Cv)
                S[lanes.R_CV + r, lane] = Cv[p, i, r // 3, r % 3]
            S[lanes.R_K, lane] = k
            S[lanes.R_LST, lane] = lanes.PENDING
            active += 1
    return active


@inline_jit
def _finish_branch(S, at, outputs):
    """The active lanes of branch i (at = (p0, m, i, branch stresses)): a failure kept for
    its point, else the new state (and the branch's own stress) written out."""
    p0, m, i, branch_stress = at
    Cv_new, tau_br = outputs[3], outputs[4]
    for lane in range(m):
        code = S[lanes.R_LST, lane]
        if code == lanes.INACTIVE:
            continue
        if code != OK:
            last = S[lanes.R_LAST, lane] if code == NOT_CONVERGED else 0.0
            _fail(S, lane, code, last)
            continue
        p = p0 + lane
        for r in range(3):
            for s in range(3):
                Cv_new[p, i, r, s] = S[lanes.R_NCV + 3 * r + s, lane]
        if branch_stress:
            for r in range(3):
                for s in range(3):
                    v = (
                        S[lanes.R_V + 3 * r, lane]
                        * S[lanes.R_TP, lane]
                        * S[lanes.R_V + 3 * s, lane]
                    )
                    v += (
                        S[lanes.R_V + 3 * r + 1, lane]
                        * S[lanes.R_TP + 1, lane]
                        * S[lanes.R_V + 3 * s + 1, lane]
                    )
                    v += (
                        S[lanes.R_V + 3 * r + 2, lane]
                        * S[lanes.R_TP + 2, lane]
                        * S[lanes.R_V + 3 * s + 2, lane]
                    )
                    tau_br[p, i, r, s] = v


@inline_jit
def _close_group(S, group, call):
    """The close of the group's points on the lanes (``lanes.close_stresses``: elastic sum,
    volumetric part, P; ``lanes.pull_backs``: the tangent), then P, the Kirchhoff stress and
    A of each point that has not failed written out; call = (inputs, params, flags,
    outputs)."""
    p0, m = group
    _, params, flags, outputs = call
    volumetric, tangent = flags[0], flags[1]
    P, A, tau_tot = outputs[0], outputs[1], outputs[2]
    lanes.close_stresses(S, params[2], volumetric)
    if tangent:
        lanes.pull_backs(S)
    for lane in range(m):
        if S[lanes.R_BAD, lane] != 0.0:
            _fail(S, lane, NOT_POSITIVE_DEFINITE, 0.0)
        if S[lanes.R_PST, lane] != OK:
            continue
        p = p0 + lane
        for r in range(3):
            for s in range(3):
                P[p, r, s] = S[lanes.R_P + 3 * r + s, lane]
                tau_tot[p, r, s] = S[lanes.R_TAU + 3 * r + s, lane]
        if tangent:
            for i in range(3):
                for j in range(3):
                    for k in range(3):
                        for n in range(3):
                            row = lanes.R_FULL + 27 * i + 9 * j + 3 * k + n
                            A[p, i, j, k, n] = S[row, lane]


@loop_jit
def _evaluate_range(points, inputs, params, flags, outputs, store):
    """The points points[0] <= p < points[1] of :func:`evaluate_points`, with the work
    buffers in ``store`` (:func:`store_size` doubles); returns as there.

    The points are taken in groups of ``lanes.W``, each point one lane; per group, branch
    after branch, the lanes at which the branch is active go through the return map
    together (``mechanics.lanes``, packed arithmetic across the lanes), and each lane adds
    the branch's stress and tangent to its own point, in branch order: every sum is taken
    in the order of the one-point loop, so the results are bitwise its own. Each point
    writes only its own rows of the outputs, so points are independent: the serial and
    the parallel loop give bitwise the same results. A failing point is reported as the
    one-point loop did (its first failure, the first failing point in point order); the
    outputs are then undefined.
    """
    F = inputs[0]
    G_all, tau_r, tol = params[0], params[1], params[3]
    eq_rtol = params[4][0]
    tangent, branch_stress = flags[1], flags[2]
    finv, frozen = _buffers(store)
    S = lanes.rows(store, BUFFER_SIZE)
    moduli = (G_all[0], params[2] if flags[0] else 0.0)
    for p0 in range(points[0], points[1], lanes.W):
        m = min(lanes.W, points[1] - p0)
        _start_group(S, (p0, m), F, outputs[5], moduli, finv)
        _frozen_branches(S, (p0, m), (inputs, params, flags, outputs), frozen)
        for i in range(tau_r.shape[0]):
            at = (p0, m, i, branch_stress)
            if _sort_lanes(S, at, inputs, params, outputs) == 0:
                continue
            lanes.trial_tensors(S)
            lanes.jacobi(S)
            lanes.trial_strains(S)
            lanes.return_map(S, tol)
            lanes.branch_results(S, G_all[i + 1])
            if tangent:
                lanes.tangents(S, G_all[i + 1], eq_rtol)
            _finish_branch(S, at, outputs)
        _close_group(S, (p0, m), (inputs, params, flags, outputs))
        for lane in range(m):
            code = S[lanes.R_PST, lane]
            if code != OK:
                return int(code), p0 + lane, S[lanes.R_PVAL, lane]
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


# Blocks per thread of the parallel loop: one set of work buffers per block (an allocation
# per point would cost ~10 % of a point's arithmetic), several blocks per thread handed out
# one at a time (chunk size 1), so that on a loaded machine a thread that is descheduled
# holds up one block and not half of the points (numba's default splits the range evenly).
_BLOCKS_PER_THREAD = 16


@cached_njit(parallel=True, error_model="numpy")
def evaluate_points_parallel(inputs, params, flags, outputs, n_blocks):
    """:func:`evaluate_points` with the points shared by numba's threads (``prange``).

    The same point function on the same inputs, each point writing only its own rows, and
    no reduction across points: the outputs are bitwise those of the serial loop, whatever
    the number of threads (``numba.set_num_threads`` of the caller). On failure the
    reported point is the first failing one in point order, as in the serial loop (the
    outputs of the other points are then undefined, as there).

    Parameters
    ----------
    inputs, params, flags, outputs : tuples
        As in :func:`evaluate_points`.
    n_blocks : int
        Blocks of consecutive points (one set of work buffers each), at least one per
        thread and at most one per point (from the caller: ``numba.get_num_threads`` in a
        compiled function would keep it out of the on-disk cache).

    Returns
    -------
    (status, point, value)
        As in :func:`evaluate_points`.
    """
    # The parallel region takes arrays and scalars only (no nested tuples): unpacked here,
    # packed again per block.
    F, Cv, dt = inputs
    G_all, tau_r, kappa, tol, limits = params
    step_tol, max_step, max_iter = tol
    eq_rtol, k_frozen, k_relaxed = limits
    volumetric, tangent, branch_stress = flags
    P, A, tau_tot, Cv_new, tau_br, J = outputs
    n_pts = F.shape[0]
    n_blocks = max(1, min(n_pts, n_blocks))
    status = np.zeros(n_blocks, dtype=np.int64)
    failed_at = np.zeros(n_blocks, dtype=np.int64)
    value = np.zeros(n_blocks)
    for blk in numba.prange(n_blocks):
        block_inputs = (F, Cv, dt)
        block_params = (
            G_all,
            tau_r,
            kappa,
            (step_tol, max_step, max_iter),
            (eq_rtol, k_frozen, k_relaxed),
        )
        block_flags = (volumetric, tangent, branch_stress)
        block_outputs = (P, A, tau_tot, Cv_new, tau_br, J)
        points = (blk * n_pts // n_blocks, (blk + 1) * n_pts // n_blocks)
        store = np.empty(store_size(tau_r.shape[0]))
        code, at, v = _evaluate_range(
            points, block_inputs, block_params, block_flags, block_outputs, store
        )
        if code != OK:
            status[blk] = code
            failed_at[blk] = at
            value[blk] = v
    for blk in range(n_blocks):
        if status[blk] != OK:
            return status[blk], failed_at[blk], value[blk]
    return OK, -1, 0.0


# The threading layers: numba takes tbb, then omp, then its own workqueue. workqueue is not
# thread-safe (two Python threads launching at once abort the process) and GNU OpenMP is not
# fork-safe (a child forked after a launch hangs in its first one), so a launch is serialised
# by a lock (a concurrent caller takes the serial loop) and a forked child stays serial
# unless the layer is fork-safe.
_LAUNCH_LOCK = threading.Lock()
_launched = {"pid": None}


def _parallel_safe() -> bool:
    pid = _launched["pid"]
    if pid is None or pid == os.getpid():
        return True
    return numba.threading_layer() in ("tbb", "workqueue")


def evaluate_points_threaded(inputs, params, flags, outputs, *, threads: int = 1):
    """:func:`evaluate_points` on ``threads`` threads (:func:`evaluate_points_parallel`).

    One thread, one point, more threads than numba has (``NUMBA_NUM_THREADS``, the number
    of CPUs unless set) capped, a concurrent call from another Python thread or a forked
    child of a process that already launched on a non-fork-safe layer: the serial loop,
    with bitwise the same results. The thread count (and the chunk size 1 of the blocks)
    is set for this call only.

    Parameters
    ----------
    inputs, params, flags, outputs : tuples
        As in :func:`evaluate_points`.
    threads : int
        Threads to use (>= 1).

    Returns
    -------
    (status, point, value)
        As in :func:`evaluate_points`.
    """
    n_threads = min(int(threads), numba.config.NUMBA_NUM_THREADS)
    if n_threads <= 1 or inputs[0].shape[0] < 2 or not _parallel_safe():
        return evaluate_points(inputs, params, flags, outputs)
    if not _LAUNCH_LOCK.acquire(blocking=False):
        return evaluate_points(inputs, params, flags, outputs)
    try:
        previous = numba.get_num_threads()
        numba.set_num_threads(n_threads)
        chunksize = numba.set_parallel_chunksize(1)
        try:
            _launched["pid"] = os.getpid()
            n_blocks = _BLOCKS_PER_THREAD * n_threads
            return evaluate_points_parallel(inputs, params, flags, outputs, n_blocks)
        finally:
            numba.set_parallel_chunksize(chunksize)
            numba.set_num_threads(previous)
    finally:
        _LAUNCH_LOCK.release()


def warm_up() -> float:
    """Compile (or load from the cache) the kernel; returns the seconds it took."""
    t0 = time.perf_counter()
    F = np.eye(3)[None].copy()
    Cv = np.eye(3)[None, None].copy()
    dt = np.ones(1)
    moduli, tau = np.array([1.0, 1.0]), np.array([1.0])
    moduli.setflags(write=False)  # the material's arrays are read-only: same signature
    tau.setflags(write=False)
    params = (moduli, tau, 1.0, (1e-10, 0.5, 60), (1e-8, 0.0, np.inf))
    outputs = (
        np.empty((1, 3, 3)),
        np.empty((1, 3, 3, 3, 3)),
        np.empty((1, 3, 3)),
        np.empty((1, 1, 3, 3)),
        np.empty((1, 1, 3, 3)),
        np.empty(1),
    )
    evaluate_points((F, Cv, dt), params, (True, True, True), outputs)
    return time.perf_counter() - t0
