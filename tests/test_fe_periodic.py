"""Periodic constraints: periodic fields, homogeneous response of a cell without holes (fixed
and free in-plane average), and the free-average cell with holes staying unbuckled."""

import numpy as np
import pytest
from scipy.optimize import brentq

from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.fe.holes import hole_shapes
from smpvisco.fe.mesh import CellGeometry, build_block_cell, build_unit_cell
from smpvisco.fe.newton import SolverOptions, newton
from smpvisco.fe.problem import Problem
from smpvisco.mechanics.material import ViscoelasticMaterial, evaluate, initial_state

MAT = ViscoelasticMaterial(1.0, 2000.0, G=np.array([]), tau=np.array([]))
TIGHT = SolverOptions(rtol=1e-12)


def compress(problem, strains, options=TIGHT):
    cell = problem.cell
    state = initial_state(MAT, (cell.n_elements, 8))
    a = np.zeros(problem.n)
    for eps in strains:
        pv = problem.prescribed_values(eps * cell.geometry.thickness)
        res = newton(problem, a, pv, state, 0.0, options=options)
        assert res.converged, res.message
        a = res.a
    return a, pv


def uniaxial_lateral_stretch(lam_z):
    """Lateral stretch of a material point under uniaxial stress (independent route)."""

    def pxx(l_t):
        F = np.diag([l_t, l_t, lam_z])[:, :, None]
        return evaluate(MAT, F, initial_state(MAT, (1,)), 0.0).P[0, 0, 0]

    return brentq(pxx, 0.5, 2.0, xtol=1e-15, rtol=1e-15)


@pytest.fixture(scope="module")
def block():
    return build_block_cell(n=4, size=2.0, thickness=0.5, layers=2, distortion=0.2, seed=1)


def test_block_without_holes_fixed_average_is_confined_compression(block):
    problem = Problem.build(block, constitutive_from_material(MAT), in_plane="fixed")
    eps = -0.03
    a, pv = compress(problem, [eps])
    u = problem.displacement(a, pv)
    X = block.points
    u_exact = np.zeros_like(X)
    u_exact[:, 2] = eps * X[:, 2]  # F = diag(1, 1, 1 + eps), homogeneous
    # Newton tolerance 1e-12 on forces ~kappa h^2: displacement error ~1e-12
    assert np.abs(u - u_exact).max() < 1e-10


def test_block_without_holes_free_average_is_uniaxial_stress(block):
    problem = Problem.build(block, constitutive_from_material(MAT), in_plane="free")
    eps = -0.1
    a, pv = compress(problem, [-0.05, eps])
    _, H = problem.fields(a, pv)
    lam = uniaxial_lateral_stretch(1 + eps)
    assert abs(H[0, 0] - (lam - 1)) < 1e-9 and abs(H[1, 1] - (lam - 1)) < 1e-9
    assert abs(H[0, 1]) < 1e-12
    u = problem.displacement(a, pv)
    X = block.points
    u_exact = X @ (np.diag([lam, lam, 1 + eps]) - np.eye(3)).T
    assert np.abs(u - u_exact).max() < 1e-9


@pytest.fixture(scope="module")
def holey():
    return build_unit_cell(CellGeometry(n_theta=4, n_radial=2))


def test_solution_is_periodic_to_round_off(holey):
    for mode in ("fixed", "free"):
        problem = Problem.build(holey, constitutive_from_material(MAT), in_plane=mode)
        a, pv = compress(problem, [-0.02, -0.04], SolverOptions())
        u = problem.displacement(a, pv)
        _, H = problem.fields(a, pv)
        H = np.zeros((3, 3)) if H is None else H
        m = holey.periodic_master
        jump = u - u[m]
        expected = (holey.points - holey.points[m]) @ H.T
        assert np.abs(jump - expected).max() < 1e-14
        if mode == "fixed":
            assert np.abs(jump).max() == 0.0


def test_free_average_cell_with_holes_scales_without_buckling(holey):
    problem = Problem.build(holey, constitutive_from_material(MAT), in_plane="free")
    eps = -0.15  # three times past the fixed-cell buckling strain (~5 %)
    a, pv = compress(problem, np.linspace(-0.025, eps, 6))
    lam = uniaxial_lateral_stretch(1 + eps)
    u = problem.displacement(a, pv)
    u_exact = holey.points @ (np.diag([lam, lam, 1 + eps]) - np.eye(3)).T
    assert np.abs(u - u_exact).max() < 1e-8
    shapes = hole_shapes(holey, u)
    np.testing.assert_allclose(shapes["area_ratio"], lam**2, rtol=1e-8)
