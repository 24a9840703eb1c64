"""The compiled material kernel against the NumPy reference route of ``material.evaluate``.

Both implement the same update (eigen-decomposition, exponential-map return, consistent
tangent); they differ in the eigen-solver (Jacobi rotations vs LAPACK), in where the local
Newton stops (per point vs per chunk) and in the closed forms of the elastic branches, all
at the round-off level. So the comparison is to a relative 1e-12 of the largest entry,
except where the reference itself is only that accurate: the divided difference
(tau_a - tau_b) / (x_a - x_b) of nearly equal eigenvalues carries a round-off of
~eps / relative gap in both routes.
"""

import numpy as np
import pytest
from numba import literal_unroll, njit

from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.mechanics import kernel, lanes
from smpvisco.mechanics.material import ViscoelasticMaterial, evaluate, initial_state

N = 12
RNG = np.random.default_rng(7)
MAT = ViscoelasticMaterial(
    G_eq=0.07, kappa=800.0, G=RNG.uniform(0.5, 40.0, N), tau=10.0 ** np.linspace(5, -15, N)
)
RTOL = 1e-12


def rel(a, b):
    """Largest difference relative to the largest entry of the reference."""
    scale = np.abs(a).max()
    return float(np.abs(a - b).max() / scale) if scale > 0 else float(np.abs(b).max())


def random_f(n, size, seed):
    rng = np.random.default_rng(seed)
    F = np.eye(3)[:, :, None] + size * rng.standard_normal((3, 3, n))
    bad = np.linalg.det(np.moveaxis(F, 2, 0)) < 0.3
    F[:, :, bad] = np.eye(3)[:, :, None]
    return F


def history(n, seed):
    """A non-trivial viscous state from two reference steps."""
    state = initial_state(MAT, (n,))
    for dt, size in ((0.3, 0.2), (50.0, 0.3)):
        state = evaluate(MAT, random_f(n, size, seed), state, dt, backend="numpy").state
        seed += 1
    return state


def both(F, state, dt, **kw):
    ref = evaluate(MAT, F, state, dt, backend="numpy", **kw)
    new = evaluate(MAT, F, state, dt, backend="compiled", **kw)
    return ref, new


def test_warm_up_reports_its_time():
    assert kernel.warm_up() >= 0.0


@pytest.mark.parametrize("dt", [0.0, 1e-30, 1e-12, 1e-3, 1.0, 1e4, 1e12, 1e40, np.inf])
@pytest.mark.parametrize("volumetric", [True, False])
def test_random_deformations_and_time_steps_from_zero_to_infinity(dt, volumetric):
    n = 300
    state = history(n, 11)
    F = random_f(n, 0.35, 3)
    ref, new = both(F, state, dt, volumetric=volumetric)
    for name in ("P", "A", "kirchhoff", "cauchy", "state", "branch_kirchhoff"):
        a, b = getattr(ref, name), getattr(new, name)
        assert a.shape == b.shape, name
        assert rel(a, b) < RTOL, (name, rel(a, b))
    np.testing.assert_allclose(new.J, ref.J, rtol=1e-14)


def test_per_point_time_steps_and_a_single_point():
    n = 64
    state = history(n, 5)
    F = random_f(n, 0.3, 9)
    dt = 10.0 ** RNG.uniform(-20, 20, n)
    dt[:5] = 0.0
    dt[5:10] = np.inf
    ref, new = both(F, state, dt)
    assert rel(ref.A, new.A) < RTOL and rel(ref.state, new.state) < RTOL
    ref1, new1 = both(F[:, :, 3], state[..., 3], 2.0)  # the uniaxial driver's call
    assert new1.A.shape == (3, 3, 3, 3) and new1.J.shape == ()
    assert rel(ref1.A, new1.A) < RTOL and rel(ref1.P, new1.P) < RTOL


def _rotation(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    return q * np.sign(np.linalg.det(q))


# (relative gap of two trial eigenvalues, allowed relative difference): exact equality and
# gaps below the equal-eigenvalue switch (1e-8) use the limit formula in both routes
# (RTOL); above it the divided difference has a round-off ~1e-16 / gap (allowed: 10x).
GAPS = [(0.0, RTOL), (1e-14, RTOL), (1e-10, RTOL), (1e-7, 1e-8), (1e-5, 1e-10), (1e-3, 1e-12)]


@pytest.mark.parametrize("gap, tol", GAPS)
@pytest.mark.parametrize("dt", [0.0, 0.5, 1e6])
def test_nearly_equal_eigenvalues(gap, tol, dt):
    F = []
    for seed in range(20):
        R1, R2 = _rotation(seed), _rotation(100 + seed)
        stretch = 1.0 + 0.2 * np.random.default_rng(seed).uniform(-1, 1)
        principal = [stretch, stretch * np.sqrt(1.0 + gap), 1.0 / stretch**2]
        F.append(R1 @ np.diag(principal) @ R2)
        if seed % 2:  # all three equal (a pure dilatation, rotated)
            F[-1] = 1.1 * R1 @ np.diag([1.0, np.sqrt(1.0 + gap), 1.0]) @ R2
    F = np.stack(F, axis=-1)
    state = initial_state(MAT, (F.shape[-1],))  # b_e^tr = b: the eigenvalues of F F^T
    ref, new = both(F, state, dt)
    assert rel(ref.P, new.P) < RTOL
    assert rel(ref.state, new.state) < RTOL
    assert rel(ref.A, new.A) < tol, rel(ref.A, new.A)


def test_no_tangent_when_none_is_asked_for():
    F = random_f(10, 0.2, 1)
    ref, new = both(F, initial_state(MAT, (10,)), 1.0, tangent=False)
    assert new.A is None and ref.A is None
    assert rel(ref.P, new.P) < RTOL


def test_purely_elastic_material():
    mat = ViscoelasticMaterial(G_eq=2.0, kappa=100.0, G=np.array([]), tau=np.array([]))
    F = random_f(50, 0.3, 2)
    ref = evaluate(mat, F, initial_state(mat, (50,)), 1.0, backend="numpy")
    new = evaluate(mat, F, initial_state(mat, (50,)), 1.0, backend="compiled")
    assert rel(ref.A, new.A) < RTOL and rel(ref.P, new.P) < RTOL
    assert new.state.shape == (0, 3, 3, 50)


def test_bad_input_gives_the_reference_errors():
    state = initial_state(MAT, ())
    for backend in ("numpy", "compiled"):
        with pytest.raises(ValueError, match="det F"):
            evaluate(MAT, np.diag([1.0, 1.0, -1.0]), state, 1.0, backend=backend)
        with pytest.raises(ValueError, match="dt_reduced"):
            evaluate(MAT, np.eye(3), state, -1.0, backend=backend)
        bad = state.copy()
        bad[0] = -np.eye(3)  # not positive definite
        with pytest.raises(ValueError, match="positive definite"):
            evaluate(MAT, np.eye(3), bad, 1.0, backend=backend)
    with pytest.raises(ValueError, match="backend"):
        evaluate(MAT, np.eye(3), state, 1.0, backend="fortran")


@pytest.mark.parametrize("prune", [True, False])
def test_fe_constitutive_compiled_equals_the_numpy_route(prune):
    """The FE wrapper (point-first state, pruning in the kernel) against the reference
    wrapper (material layout, frozen branches lumped through material.evaluate)."""
    shape = (40, 8)
    n = shape[0] * shape[1]
    ref_c = constitutive_from_material(MAT, prune=prune, backend="numpy")
    new_c = constitutive_from_material(MAT, prune=prune, backend="compiled")
    ref_s, new_s = ref_c.initial_state(shape), new_c.initial_state(shape)
    for step, dt in enumerate((1e-12, 1.0, 1e3, 1e12, 0.0)):
        F = random_f(n, 0.25, 20 + step).reshape(3, 3, *shape)
        P1, A1, ref_s = ref_c.isochoric(F, ref_s, dt, True)
        P2, A2, new_s = new_c.isochoric(F, new_s, dt, True)
        assert P2.shape == P1.shape and A2.shape == A1.shape
        assert rel(P1, P2) < RTOL and rel(A1, A2) < RTOL, (dt, rel(P1, P2), rel(A1, A2))
        as_material = np.moveaxis(new_s, (2, 3, 4), (0, 1, 2))
        assert rel(ref_s, as_material) < RTOL
    with pytest.raises(ValueError, match="point-first"):
        new_c.isochoric(F, ref_s, 1.0, False)


@pytest.mark.parametrize("dt", [0.0, 1e-3, 1.0, 1e12, np.inf])
def test_point_evaluator_is_evaluate_at_one_point(dt):
    """The strip driver's buffered one-point call is the same kernel call as evaluate:
    bitwise the same results, and arrays that later calls do not overwrite."""
    from smpvisco.mechanics.material import PointEvaluator

    point = PointEvaluator(MAT)
    F, state = random_f(2, 0.2, 21), history(2, 23)
    first = point(F[:, :, 0], state[..., 0], dt)
    kept = {name: np.copy(getattr(first, name)) for name in first.__dataclass_fields__}
    for p in (1, 0):
        got = point(F[:, :, p], state[..., p], dt)
        ref = evaluate(MAT, F[:, :, p], state[..., p], dt, backend="compiled")
        for name in ref.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(got, name), getattr(ref, name), err_msg=name)
    for name, value in kept.items():  # the first result was not overwritten by later calls
        np.testing.assert_array_equal(getattr(first, name), value, err_msg=name)


def test_point_evaluator_raises_like_evaluate():
    from smpvisco.mechanics.material import PointEvaluator

    point = PointEvaluator(MAT)
    state = initial_state(MAT, ())
    with pytest.raises(ValueError, match="det F must be positive"):
        point(np.diag([1.0, 1.0, -1.0]), state, 1.0)
    with pytest.raises(ValueError, match="dt_reduced must be >= 0"):
        point(np.eye(3), state, -1.0)


@njit
def _label_pieces(store, pieces):
    """Add each piece's number to its entries (pieces: a tuple of views of store)."""
    label = 0
    for piece in literal_unroll(pieces):
        label += 1
        flat = piece.reshape(-1)
        for i in range(flat.size):
            flat[i] += label
    return label


def _flatten(tree):
    """The arrays of nested tuples, in order."""
    out = ()
    for part in tree:
        out += _flatten(part) if isinstance(part, tuple) else (part,)
    return out


@njit
def _work_buffers(store):
    return kernel._buffers(store)


def test_work_buffers_tile_their_store_without_overlap():
    """The point's work arrays are hand-placed views of one store (no reference count):
    each entry of the store belongs to exactly one of them, and writing one changes no
    other. Every entry is labelled by the one view it lies in, so an overlap (a sum of two
    labels) or a gap (0) shows."""
    store = np.zeros(kernel.BUFFER_SIZE)
    pieces = _flatten(_work_buffers(store))
    n = _label_pieces(store, pieces)
    sizes = [p.size for p in pieces]
    assert sum(sizes) == kernel.BUFFER_SIZE
    expected = np.repeat(np.arange(1, n + 1), sizes)
    np.testing.assert_array_equal(store, expected)


def test_lane_rows_tile_the_rest_of_the_store_without_overlap():
    """The lanes' rows follow the point's buffers in the store (kernel.store_size), and the
    named blocks of rows tile them: each row belongs to exactly one block."""
    assert kernel.store_size(27) == kernel.BUFFER_SIZE + lanes.ROWS * lanes.W
    starts = sorted(lanes._ROWS.values())
    sizes = dict(lanes._LAYOUT)
    ends = sorted(start + sizes[name] for name, start in lanes._ROWS.items())
    assert starts[0] == 0 and ends[-1] == lanes.ROWS
    assert starts[1:] == ends[:-1]
    # the pull-back's 81 + 81 rows reuse the rows of the branch at hand (from K on), free
    # once every branch is added; what it reads (the point's rows) lies before them
    assert lanes.R_HALF >= lanes.R_K and lanes.R_HALF + 81 <= lanes.R_NN + 27
    assert lanes.R_FULL >= lanes.R_K and lanes.R_FULL + 81 <= lanes.ROWS
    assert lanes.R_FULL >= lanes.R_HALF + 81 or lanes.R_FULL + 81 <= lanes.R_HALF
    point_rows = ("F", "FI", "CSUM", "TAU", "A6", "PST", "BAD", "J", "KJ2", "B", "P")
    assert all(lanes._ROWS[name] + sizes[name] <= lanes.R_K for name in point_rows)
