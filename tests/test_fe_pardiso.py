"""The optional PARDISO solver (fe.newton, linear_solver "pardiso") against SuperLU and
against dense linear algebra; skipped when pypardiso (requirements-pardiso.txt) is missing.

Tolerances: both solvers are backward stable, so each solution has a backward error
||K x - b|| / (||K|| ||x||) of a few 1e-16 (1e-13 leaves room for the pivot growth of an
indefinite LDL^T); their solutions then differ by at most cond(K) x that. The tangents
here have cond(K) < 1e5 (kappa / G ~ 1e2 times the mesh's own 1e2 to 1e3), hence 1e-9
relative for the difference of the solutions (measured 2e-12 on the default mesh).
"""

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp

from smpvisco.fe import newton as nt
from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.fe.mesh import CellGeometry, build_block_cell, build_unit_cell
from smpvisco.fe.problem import Problem
from smpvisco.mechanics.material import ViscoelasticMaterial

pytestmark = pytest.mark.skipif(not nt.pardiso_available(), reason="pypardiso not installed")

MAT = ViscoelasticMaterial(0.1, 300.0, G=np.array([5.0, 20.0]), tau=np.array([1e3, 1.0]))
SUPERLU = nt.SolverOptions()
PARDISO = dataclasses.replace(SUPERLU, linear_solver="pardiso")


def _tangent(seed=5, layers=2):
    rng = np.random.default_rng(seed)
    cell = build_block_cell(n=3, size=1.0, thickness=0.5, layers=layers, distortion=0.2, seed=4)
    problem = Problem.build(cell, constitutive_from_material(MAT), "fixed")
    state = problem.constitutive.initial_state((problem.disc.n_elements, problem.disc.n_quad))
    a = 0.01 * rng.standard_normal(problem.n)
    ev = problem.evaluate(a, problem.prescribed_values(-0.01), state, 0.5)
    assert ev.ok
    return problem, ev.K, rng.standard_normal(problem.n)


def _backward_error(K, x, b):
    return np.linalg.norm(K @ x - b) / (sp.linalg.norm(K) * np.linalg.norm(x))


def test_pardiso_solution_agrees_with_superlu():
    _, K, b = _tangent()
    x_lu = nt.factorize(K, SUPERLU).solve(b)
    x_par = nt.factorize(K, PARDISO).solve(b)
    assert isinstance(nt.factorize(K, PARDISO), nt.PardisoFactorization)
    assert _backward_error(K, x_par, b) <= 1e-13
    assert _backward_error(K, x_lu, b) <= 1e-13
    assert np.abs(x_par - x_lu).max() <= 1e-9 * np.abs(x_lu).max()


def test_reused_analysis_factorises_new_values_of_the_same_pattern():
    """The second matrix takes the cached ordering; its solution must be its own."""
    _, K, b = _tangent()
    nt.factorize(K, PARDISO)
    K2 = K.copy()
    K2.data = K.data * (1.0 + 0.3 * np.random.default_rng(1).random(K.nnz))
    K2 = (0.5 * (K2 + K2.T)).tocsc()  # symmetric again, same pattern
    K2.sort_indices()
    x = nt.factorize(K2, PARDISO).solve(b)
    assert _backward_error(K2, x, b) <= 1e-13


def test_inertia_equals_dense_eigenvalue_count():
    """Shifted tangents K - s I with 0, a few and many negative eigenvalues: PARDISO's count
    equals numpy's (eigvalsh of the dense matrix) and SuperLU's symmetric-mode count."""
    _, K, _ = _tangent()
    eigenvalues = np.linalg.eigvalsh(K.toarray())
    identity = sp.identity(K.shape[0], format="csc")
    for index in (0, 3, 40):
        s = 0.5 * (eigenvalues[index] + eigenvalues[index + 1]) if index else -1.0
        Ks = (K - s * identity).tocsc()
        Ks.sort_indices()
        expected = int(np.count_nonzero(eigenvalues < s))
        assert expected == (index + 1 if index else 0)
        assert nt.factorize(Ks, PARDISO).negative_pivots in (expected, None)
        assert nt.factorize(Ks, SUPERLU).negative_pivots == expected


def test_newton_converges_to_the_same_equilibrium_with_both_solvers():
    """A compressed cell with holes (the affine state of a block would be exact at once)."""
    geometry = CellGeometry(
        pitch=1.0,
        radius_over_pitch=0.4,
        thickness_over_pitch=0.25,
        ellipticity=0.01,
        ellipse_angle_deg=0.0,
        n_theta=2,
        n_radial=2,
        layers=1,
        radial_growth=1.0,
    )
    problem = Problem.build(build_unit_cell(geometry), constitutive_from_material(MAT), "free")
    state = problem.constitutive.initial_state((problem.disc.n_elements, problem.disc.n_quad))
    prescribed = problem.prescribed_values(-0.03 * geometry.thickness_over_pitch)
    a0 = np.zeros(problem.n)
    lu = nt.newton(problem, a0, prescribed, state, 0.5, options=SUPERLU)
    par = nt.newton(problem, a0, prescribed, state, 0.5, options=PARDISO)
    assert lu.converged and par.converged and lu.iterations >= 2
    assert par.iterations == lu.iterations and par.negative_pivots == lu.negative_pivots == 0
    # both stop at ||r|| <= rtol x force scale: the equilibria agree to the Newton tolerance
    assert np.abs(par.a - lu.a).max() <= 1e-8 * np.abs(lu.a).max()


def test_unknown_linear_solver_is_refused():
    _, K, _ = _tangent()
    with pytest.raises(ValueError, match="linear_solver must be one of"):
        nt.factorize(K, dataclasses.replace(SUPERLU, linear_solver="umfpack"))
