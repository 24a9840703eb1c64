"""smpvisco.fe.warm compiles the signatures the package's own calls use: after it, the
material's routes and an FE evaluation compile nothing more (else the warm-up before the
test workers would leave them compiling)."""

from __future__ import annotations

import numpy as np

from smpvisco.fe import assembly_kernel, warm
from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.fe.mesh import build_block_cell
from smpvisco.fe.problem import Problem
from smpvisco.mechanics import kernel
from smpvisco.mechanics.material import (
    PointEvaluator,
    ViscoelasticMaterial,
    evaluate,
    evaluate_point_first,
)

# The entry points called from Python. A kernel called only from compiled code
# (kernel._evaluate_range, assembly_kernel._assemble_elements) lists no signature when its
# caller is loaded from numba's on-disk cache, as after make test's warm-up: a new argument
# type still shows as a new signature of the entry point it comes through.
DISPATCHERS = (
    kernel.evaluate_points,
    kernel.evaluate_points_parallel,
    assembly_kernel.kinematics,
    assembly_kernel.assemble,
)
MAT = ViscoelasticMaterial(0.1, 700.0, G=np.array([5.0, 20.0]), tau=np.array([1e3, 1.0]))


def _package_calls():
    F = np.eye(3) + 0.01 * np.arange(9.0).reshape(3, 3)
    state = np.tile(np.eye(3), (2, 1, 1))
    evaluate(MAT, F, state, 0.5)
    evaluate(MAT, F, state, 0.5, volumetric=False, tangent=False)
    PointEvaluator(MAT)(F, state, 0.5)
    # one step per point: evaluate broadcasts it to a read-only view
    F4, state4 = np.repeat(F[..., None], 4, axis=2), np.repeat(state[..., None], 4, axis=3)
    evaluate(MAT, F4, state4, np.linspace(0.0, 1.0, 4))
    frozen = np.full(4, 0.5)
    frozen.setflags(write=False)
    evaluate_point_first(MAT, np.moveaxis(F4, 2, 0), np.moveaxis(state4, 3, 0), frozen)
    Fp, Cv = np.tile(F, (4, 1, 1)), np.tile(np.eye(3), (4, 2, 1, 1))
    for threads in (1, 2):
        evaluate_point_first(MAT, Fp, Cv, np.full(4, 0.5), limits=(1e-9, 1e9), threads=threads)
    evaluate_point_first(MAT, Fp, Cv, np.zeros(4), tangent=False, branch_stress=False)
    cell = build_block_cell(n=2, size=1.0, thickness=0.5, layers=1)
    for in_plane in ("fixed", "free"):
        problem = Problem.build(cell, constitutive_from_material(MAT), in_plane)
        shape = (problem.disc.n_elements, problem.disc.n_quad)
        state0 = problem.constitutive.initial_state(shape)
        prescribed = problem.prescribed_values(-0.01 * cell.geometry.thickness)
        for tangent in (True, False):
            ev = problem.evaluate(np.zeros(problem.n), prescribed, state0, 0.3, tangent=tangent)
            assert ev.ok


def test_package_calls_after_the_warm_up_compile_nothing_new(capsys):
    warm.main()
    assert "numba kernels compiled or loaded" in capsys.readouterr().out
    warmed = [set(d.signatures) for d in DISPATCHERS]
    assert all(warmed)
    _package_calls()
    assert [set(d.signatures) for d in DISPATCHERS] == warmed
