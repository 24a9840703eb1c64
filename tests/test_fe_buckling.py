"""The buckled branch: after thickness compression the holes are alternating ellipses."""

import numpy as np
import pytest

from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.fe.buckling import lowest_modes
from smpvisco.fe.holes import alternating_pattern, hole_shapes
from smpvisco.fe.mesh import CellGeometry, build_unit_cell
from smpvisco.fe.newton import Factorization
from smpvisco.fe.problem import Problem
from smpvisco.fe.stepping import MembraneSolveOptions, SteppingOptions, run_membrane_protocol
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import build_protocol

# the N = 0 limit of the paper's model: neo-Hookean + U(J), kappa / G = 5000 (rubbery state)
RUBBER = ViscoelasticMaterial(1.0, 5000.0, G=np.array([]), tau=np.array([]))


def compression(strain):
    return build_protocol(
        "compress",
        {
            "initial_temperature_C": 160.0,
            "segments": [{"kind": "strain_ramp", "strain_target": strain, "duration_s": 100.0}],
        },
    )


def run_compression(geometry, strain, monitor=True):
    from smpvisco.fe.buckling import BucklingOptions

    cell = build_unit_cell(geometry)
    problem = Problem.build(cell, constitutive_from_material(RUBBER))
    options = MembraneSolveOptions(
        stepping=SteppingOptions(max_strain_increment=0.01),
        buckling=BucklingOptions(monitor=monitor),
    )
    run = run_membrane_protocol(problem, compression(strain), None, options)
    return cell, problem, run


def test_lowest_modes_agree_with_dense_eigenvalues():
    cell = build_unit_cell(CellGeometry(n_theta=4, n_radial=2))
    problem = Problem.build(cell, constitutive_from_material(RUBBER))
    state = problem.constitutive.initial_state((cell.n_elements, 8))
    a = np.zeros(problem.n)
    ev = problem.evaluate(a, problem.prescribed_values(0.0), state, 0.0)
    vals, _ = lowest_modes(ev.K, 3)
    dense = np.linalg.eigvalsh(ev.K.toarray())
    # Lanczos tolerance 1e-10 relative to the shifted spectrum
    np.testing.assert_allclose(vals, dense[:3], rtol=1e-7)
    assert Factorization(ev.K).negative_pivots == int((dense < 0).sum())


def test_lowest_modes_are_reproducible():
    # a buckled run must not depend on ARPACK's random start vector: the same tangent gives
    # the same modes bit for bit (this failed with ARPACK's own start vector)
    cell = build_unit_cell(CellGeometry(n_theta=4, n_radial=2))
    problem = Problem.build(cell, constitutive_from_material(RUBBER))
    state = problem.constitutive.initial_state((cell.n_elements, 8))
    ev = problem.evaluate(np.zeros(problem.n), problem.prescribed_values(0.0), state, 0.0)
    first, second = lowest_modes(ev.K, 3), lowest_modes(ev.K, 3)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])


def test_compression_forms_alternating_ellipses():
    cell, problem, run = run_compression(CellGeometry(n_theta=4, n_radial=2), -0.12)
    assert run.status == "completed"
    accepted = [b for b in run.branch_switches if b["accepted"]]
    assert len(accepted) == 1
    # the switch happens just past the bifurcation (~5 % on fine meshes, stiffer coarse mesh)
    assert -0.09 < accepted[0]["strain"] < -0.03
    shapes = hole_shapes(cell, run.final_displacement)
    assert np.all(shapes["aspect_ratio"] > 1.3), shapes["aspect_ratio"]
    assert alternating_pattern(shapes["orientation_deg"]), shapes["orientation_deg"]
    # the imperfect hole 0 (major axis along x) keeps its major axis along x
    assert abs(shapes["orientation_deg"][0]) < 10.0
    # ... and the buckled state is stable (no negative eigenvalue of the tangent)
    assert run.steps[-1]["negative_eigenvalues"] == 0


def test_without_branch_switching_the_holes_stay_round():
    """The reason for the monitoring: plain Newton with the 0.14 % ellipse stays symmetric."""
    cell, problem, run = run_compression(CellGeometry(n_theta=4, n_radial=2), -0.12, False)
    shapes = hole_shapes(cell, run.final_displacement)
    assert np.all(shapes["aspect_ratio"] < 1.05), shapes["aspect_ratio"]


@pytest.mark.slow
def test_full_first_compression_default_mesh():
    cell, problem, run = run_compression(CellGeometry(n_theta=8, n_radial=4), -0.25)
    shapes = hole_shapes(cell, run.final_displacement)
    assert alternating_pattern(shapes["orientation_deg"])
    assert np.all(shapes["aspect_ratio"] > 2.5)
    # volume conservation of the material squeezes the hole area (fixed in-plane cell):
    # A_holes / A_holes,0 = 1 - (1/0.75 - 1) A_solid / A_holes, about 0.66 for r/p = 0.4
    A_h = 4 * np.pi * 0.4**2
    A_s = 4.0 - A_h
    expected = 1 - (1 / 0.75 - 1) * A_s / A_h
    np.testing.assert_allclose(shapes["area_ratio"].mean(), expected, rtol=0.02)
