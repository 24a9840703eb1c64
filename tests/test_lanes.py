"""The lane kernel (``mechanics.lanes`` in ``kernel.evaluate_points``) against the
one-point loop it replaced (``tests/helpers/pointwise_kernel.py``), bitwise.

Both do, per branch-point, the same floating-point operations in the same order, the
lane kernel on rows of ``lanes.W`` points with selects where the one-point loop branches,
and neither lets the compiler reassociate or contract (no fastmath, no FMA): so the
outputs must be identical bit for bit, with no tolerance, for every mix of frozen,
relaxed and active branches within a group of lanes, for point counts that do not fill
the last group, with and without the tangent and the branch stresses, and on the error
paths (the status, point and value the one-point loop returned). The finite-difference
check of the tangent (tests/test_material.py) and the NumPy reference route
(tests/test_kernel.py) cover the lane kernel too, as the compiled backend.
"""

import numpy as np
import pytest
from helpers import pointwise_kernel
from helpers.kernel_cases import N, random_case, run

from smpvisco.mechanics import kernel, lanes
from smpvisco.mechanics.material_reference import MAX_STEP

# one worker: the one-point loop compiles (tens of seconds) on first use, so in a clean
# clone the two xdist workers would each compile it
pytestmark = pytest.mark.xdist_group("lanes")


def both(F, state, dt, **kw):
    new = run(kernel.evaluate_points, F, state, dt, **kw)
    old = run(pointwise_kernel.evaluate_points, F, state, dt, **kw)
    return new, old


def assert_bitwise(new, old):
    assert new[0] == old[0]
    for x, y in zip(new[1], old[1], strict=True):
        # equal_nan: rows a route leaves unwritten (no tangent, no branch stresses) stay NaN
        assert np.array_equal(x, y, equal_nan=True)


@pytest.mark.parametrize("limits", [(0.0, np.inf), (1e-9, 1e9)])
@pytest.mark.parametrize("n", [1, lanes.W - 1, lanes.W, 3 * lanes.W + 5, 500])
def test_the_lanes_are_bitwise_the_one_point_loop(n, limits):
    # random_case: per-point time steps from 1e-20 to 1e20 with zeros and infinities, so
    # a group's lanes mix frozen, relaxed and active branches
    F, state, dt = random_case(n, n + 1)
    new, old = both(F, state, dt, limits=limits)
    assert new[0] == (kernel.OK, -1, 0.0)
    assert_bitwise(new, old)


@pytest.mark.parametrize("flags", [(True, False, False), (False, True, False), (True, True, False)])
def test_flags_without_tangent_or_branch_stresses(flags):
    F, state, dt = random_case(3 * lanes.W + 3, 2)
    assert_bitwise(*both(F, state, dt, flags=flags))


def test_one_time_step_for_all_points_as_in_the_fe():
    F, state, _ = random_case(4 * lanes.W, 6)
    for dt in (0.0, 1e-3, 5.0, 1e6, np.inf):
        assert_bitwise(*both(F, state, np.full(F.shape[0], dt), limits=(1e-9, 1e9)))


def test_equal_and_nearly_equal_trial_eigenvalues():
    # b_e^tr = F F^T from the initial state: a pure rotation (all equal), a uniaxial
    # stretch (two equal) and gaps around the equal-eigenvalue switch of the tangent
    n = 2 * lanes.W
    rng = np.random.default_rng(3)
    F = np.empty((n, 3, 3))
    for p in range(n):
        q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        q *= np.sign(np.linalg.det(q))
        gap = (0.0, 1e-12, 1e-9, 1e-7, 1e-3)[p % 5]
        F[p] = q @ np.diag([1.05, 1.05 * np.sqrt(1.0 + gap), 1.0 / 1.05**2])
    state = np.broadcast_to(np.eye(3), (n, N, 3, 3)).copy()
    F[0] = np.eye(3)
    assert_bitwise(*both(F, state, np.full(n, 0.7)))


def test_failures_are_reported_as_by_the_one_point_loop():
    n = 3 * lanes.W
    F, state, dt = random_case(n, 9)
    dt[:] = 1.0  # every branch that is not frozen at this step active
    bad_j = F.copy()
    bad_j[lanes.W + 3] = np.diag([1.0, 1.0, -2.0])
    bad_j[2 * lanes.W + 1] = -np.eye(3)
    new, old = both(bad_j, state, dt)
    assert new[0] == old[0] == (kernel.NON_POSITIVE_J, lanes.W + 3, -2.0)
    bad_state = state.copy()
    bad_state[lanes.W + 5, N - 1] = -np.eye(3)  # a trial tensor that is not positive definite
    new, old = both(F, bad_state, dt)
    assert new[0] == old[0] and new[0][:2] == (kernel.NOT_POSITIVE_DEFINITE, lanes.W + 5)
    new, old = both(F, state, dt, tol=(1e-300, MAX_STEP, 1))  # one iteration, never enough
    assert new[0] == old[0] and new[0][0] == kernel.NOT_CONVERGED
    bad_sum = state.copy()
    bad_sum[2 * lanes.W + 2] = -np.eye(3)  # every branch frozen: an elastic sum not definite
    new, old = both(F, bad_sum, np.zeros(n))
    assert new[0] == old[0] == (kernel.NOT_POSITIVE_DEFINITE, 2 * lanes.W + 2, 0.0)
