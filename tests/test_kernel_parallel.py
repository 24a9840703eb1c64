"""The parallel point loop of the material kernel against the serial one, bitwise.

Each point is computed by the same compiled point function and writes only its own rows;
nothing is summed across points. So the outputs must be identical bit for bit (no
tolerance), for every thread count, pruning limits and error path.
"""

import os
import subprocess
import sys
import threading
import warnings

import numba
import numpy as np
import pytest
from helpers.kernel_cases import MAT, random_case, run

from smpvisco.mechanics import kernel
from smpvisco.mechanics.material import evaluate_point_first


def assert_bitwise(a, b):
    for x, y in zip(a, b, strict=True):
        # array_equal with equal_nan: the unused tangent rows stay NaN in both
        assert np.array_equal(x, y, equal_nan=True)


@pytest.mark.parametrize("limits", [(0.0, np.inf), (1e-9, 1e9)])
@pytest.mark.parametrize("n", [2, 3, 37, 1000])
def test_parallel_loop_is_bitwise_the_serial_one(n, limits):
    F, state, dt = random_case(n, n)
    s_ref, ref = run(kernel.evaluate_points, F, state, dt, limits=limits)
    assert s_ref == (kernel.OK, -1, 0.0)
    previous = numba.get_num_threads()
    for threads in sorted({1, 2, numba.config.NUMBA_NUM_THREADS}):
        numba.set_num_threads(threads)
        try:
            for n_blocks in (1, 2, 7, 8 * threads, n + 5):
                s_par, par = run(
                    kernel.evaluate_points_parallel, F, state, dt, limits=limits, n_blocks=n_blocks
                )
                assert s_par == s_ref
                assert_bitwise(ref, par)
        finally:
            numba.set_num_threads(previous)


@pytest.mark.parametrize(
    "flags", [(False, True, False), (True, False, True), (False, False, False)]
)
def test_flags_without_tangent_or_branch_stresses(flags):
    F, state, dt = random_case(200, 3)
    _, ref = run(kernel.evaluate_points, F, state, dt, flags=flags)
    _, par = run(kernel.evaluate_points_threaded, F, state, dt, flags=flags, threads=2)
    assert_bitwise(ref, par)


def test_the_first_failing_point_is_reported_as_in_the_serial_loop():
    F, state, dt = random_case(400, 5)
    F[300] = -np.eye(3)  # det F < 0 at two points; the serial loop stops at the first
    F[123] = np.diag([1.0, 1.0, -2.0])
    s_ref, _ = run(kernel.evaluate_points, F, state, dt)
    s_par, _ = run(kernel.evaluate_points_threaded, F, state, dt, threads=2)
    assert s_ref == (kernel.NON_POSITIVE_J, 123, -2.0)
    assert s_par == s_ref


def test_point_first_route_with_threads_is_bitwise_the_serial_one():
    F, state, dt = random_case(300, 8)
    one = evaluate_point_first(MAT, F, state, dt, limits=(1e-9, 1e9))
    two = evaluate_point_first(MAT, F, state, dt, limits=(1e-9, 1e9), threads=2)
    for x, y in zip(one, two, strict=True):
        assert np.array_equal(x, y)


def test_more_threads_than_numba_has_are_capped():
    F, state, dt = random_case(50, 2)
    _, ref = run(kernel.evaluate_points, F, state, dt)
    _, par = run(kernel.evaluate_points_threaded, F, state, dt, threads=10_000)
    assert_bitwise(ref, par)
    assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS  # restored


def test_concurrent_calls_from_python_threads_do_not_crash_and_agree():
    F, state, dt = random_case(500, 4)
    _, ref = run(kernel.evaluate_points, F, state, dt)
    results, errors = [None] * 4, []

    def work(i):
        try:
            results[i] = run(kernel.evaluate_points_threaded, F, state, dt, threads=2)[1]
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    pool = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in pool:
        t.start()
    for t in pool:
        t.join()
    assert not errors
    for out in results:
        assert_bitwise(ref, out)


def test_a_call_during_a_launch_takes_the_serial_loop():
    F, state, dt = random_case(100, 9)
    _, ref = run(kernel.evaluate_points, F, state, dt)
    with kernel._LAUNCH_LOCK:  # as if called back from inside a launch: no deadlock
        _, out = run(kernel.evaluate_points_threaded, F, state, dt, threads=2)
    assert_bitwise(ref, out)


CHILD = """
import numpy as np, numba, os, sys
sys.path[:0] = {path!r}
import test_kernel_parallel as t
from helpers.kernel_cases import MAT, random_case, run

from smpvisco.mechanics import kernel
F, state, dt = t.random_case(300, 6)
_, ref = t.run(kernel.evaluate_points, F, state, dt)
_, par = t.run(kernel.evaluate_points_threaded, F, state, dt, threads=2)
t.assert_bitwise(ref, par)
t.test_concurrent_calls_from_python_threads_do_not_crash_and_agree()
t.test_a_call_during_a_launch_takes_the_serial_loop()
pid = os.fork()  # a child forked after a launch must neither hang nor crash
if pid == 0:
    _, again = t.run(kernel.evaluate_points_threaded, F, state, dt, threads=2)
    t.assert_bitwise(ref, again)
    os._exit(0)
_, code = os.waitpid(pid, 0)
assert code == 0, code
print(numba.threading_layer())
"""


@pytest.mark.parametrize("layer", ["workqueue", "default"])
def test_each_threading_layer_in_a_fresh_process_and_after_fork(layer):
    env = {**os.environ, "NUMBA_THREADING_LAYER": layer, "NUMBA_NUM_THREADS": "2"}
    path = [os.path.dirname(__file__)] + sys.path
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # fork in a threaded parent
        out = subprocess.run(
            [sys.executable, "-c", CHILD.format(path=path)],
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
    assert out.returncode == 0, out.stderr[-2000:]
    if layer == "workqueue":
        assert out.stdout.strip() == "workqueue"


def test_fe_evaluation_with_two_threads_is_bitwise_one_thread():
    from smpvisco.fe.assembly import constitutive_from_material
    from smpvisco.fe.mesh import build_block_cell
    from smpvisco.fe.problem import Problem

    cell = build_block_cell(n=3, size=1.0, thickness=0.5)
    out = []
    for threads in (1, 2):
        problem = Problem.build(cell, constitutive_from_material(MAT, threads=threads))
        state = problem.constitutive.initial_state((cell.n_elements, problem.disc.n_quad))
        a = np.random.default_rng(1).uniform(-1e-3, 1e-3, problem.n)
        ev = problem.evaluate(a, problem.prescribed_values(-0.02), state, 3.0)
        out.append((ev.r, ev.K.data, ev.state))
    for x, y in zip(*out, strict=True):
        assert np.array_equal(x, y)


@pytest.mark.parametrize("bad", [0, -1, 1.5, "2", True])
def test_threads_must_be_a_positive_integer(bad):
    from smpvisco.fe.assembly import constitutive_from_material

    if bad is True:  # bool is an int subclass: 1 thread, accepted
        constitutive_from_material(MAT, threads=bad)
        return
    with pytest.raises(ValueError, match="threads must be an integer >= 1"):
        constitutive_from_material(MAT, threads=bad)


def test_the_config_schema_rejects_a_bad_thread_count():
    import jsonschema
    import yaml

    from smpvisco.core import errors

    path = os.path.join(os.path.dirname(errors.__file__), "schemas", "membrane.schema.yaml")
    with open(path) as fh:
        solver = yaml.safe_load(fh)["$defs"]["membrane"]["properties"]["solver"]
    assert solver["properties"]["threads"]["default"] == 2
    jsonschema.validate({"threads": 1}, solver)
    for bad in (0, 1.5, "2"):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate({"threads": bad}, solver)
