"""Q1/P0 mechanics: patch test, single-element uniaxial test, locking, Newton convergence,
and the exactness of branch pruning against the full material evaluation."""

import numpy as np
import pytest
from scipy.optimize import brentq
from skfem import MeshHex

from smpvisco.fe.assembly import Constitutive, constitutive_from_material, discretise
from smpvisco.fe.mesh import CellGeometry, build_unit_cell
from smpvisco.fe.newton import SolverOptions, newton
from smpvisco.fe.periodic import dirichlet_dofmap
from smpvisco.fe.problem import Problem
from smpvisco.mechanics.material import ViscoelasticMaterial, evaluate, initial_state

RUBBER = ViscoelasticMaterial(1.0, 5000.0, G=np.array([]), tau=np.array([]))
VISCO = ViscoelasticMaterial(0.1, 700.0, G=np.array([5.0, 20.0]), tau=np.array([10.0, 0.5]))


def block_mesh(nx, ny, nz, lx=1.0, ly=1.0, lz=1.0, distortion=0.0, seed=0):
    m = MeshHex.init_tensor(
        np.linspace(0, lx, nx + 1), np.linspace(0, ly, ny + 1), np.linspace(0, lz, nz + 1)
    )
    p = m.p.copy()
    if distortion:
        rng = np.random.default_rng(seed)
        h = np.array([lx / nx, ly / ny, lz / nz])[:, None]
        inner = np.all((p > 1e-12) & (p < np.array([[lx], [ly], [lz]]) - 1e-12), axis=0)
        p[:, inner] += distortion * h * rng.uniform(-1, 1, (3, int(inner.sum())))
    return MeshHex(p, m.t)


def solve_static(problem, prescribed, state, dt=0.0, f_ext=None, a0=None, options=None):
    a0 = np.zeros(problem.n) if a0 is None else a0
    res = newton(
        problem, a0, prescribed, state, dt, f_ext=f_ext, options=options or SolverOptions()
    )
    assert res.converged, res.message
    return res


def test_patch_test_homogeneous_deformation_on_distorted_mesh():
    mesh = block_mesh(3, 3, 3, distortion=0.25, seed=3)
    disc = discretise(mesh)
    X = disc.points
    boundary = np.any((X < 1e-12) | (X > 1 - 1e-12), axis=1)
    prescribed = np.repeat(boundary[:, None], 3, axis=1)
    F0 = np.array([[1.05, 0.10, -0.02], [0.03, 0.93, 0.08], [0.0, -0.05, 1.01]])
    u_exact = X @ (F0 - np.eye(3)).T
    problem = Problem.from_parts(
        disc, constitutive_from_material(RUBBER), dirichlet_dofmap(disc.conn, prescribed)
    )
    state = initial_state(RUBBER, (disc.n_elements, disc.n_quad))
    # the exact field must already be in equilibrium (interior forces cancel) ...
    a_exact = problem.dofmap.restrict(u_exact, None)
    ev = problem.evaluate(a_exact, u_exact, state, 0.0, tangent=False)
    # tolerance: round-off of sums of forces of size kappa*h^2 ~ 5e2 with ~30 terms
    assert np.abs(ev.r).max() < 1e-10 * ev.force_scale
    # ... and Newton from zero must find it, with the element dilatation det F0 everywhere
    res = solve_static(problem, u_exact, state, options=SolverOptions(rtol=1e-13))
    u = problem.displacement(res.a, u_exact)
    # residual 1e-13 x force scale over a stiffness ~kappa h: displacement error ~1e-13
    assert np.abs(u - u_exact).max() < 1e-11
    np.testing.assert_allclose(res.evaluation.theta, np.linalg.det(F0), rtol=1e-12, atol=0)


def _uniaxial_problem(mat):
    mesh = block_mesh(1, 1, 1)
    disc = discretise(mesh)
    X = disc.points
    prescribed = np.zeros((8, 3), dtype=bool)
    prescribed[X[:, 0] < 1e-12, 0] = True  # symmetry planes x = 0, y = 0, z = 0
    prescribed[X[:, 1] < 1e-12, 1] = True
    prescribed[X[:, 2] < 1e-12, 2] = True
    top = X[:, 2] > 1 - 1e-12
    prescribed[top, 2] = True
    problem = Problem.from_parts(
        disc, constitutive_from_material(mat), dirichlet_dofmap(disc.conn, prescribed)
    )
    return problem, top


def _lateral_stretch_free(mat, lam, state, dt):
    """Independent route: the material point under F = diag(l, l, lam) with P_xx = 0."""

    def pxx(l_t):
        F = np.diag([l_t, l_t, lam])[:, :, None]
        return evaluate(mat, F, state, dt, volumetric=True, tangent=False).P[0, 0, 0]

    l_t = brentq(pxx, 0.5, 2.0, xtol=1e-15, rtol=1e-15)
    F = np.diag([l_t, l_t, lam])[:, :, None]
    r = evaluate(mat, F, state, dt, volumetric=True, tangent=False)
    return l_t, r.P[2, 2, 0], r.state


@pytest.mark.parametrize("mat", [RUBBER, VISCO], ids=["neo-Hookean", "two-branch visco"])
def test_single_element_uniaxial_matches_material_point(mat):
    problem, top = _uniaxial_problem(mat)
    state_fe = problem.constitutive.initial_state((1, 8))
    state_mp = initial_state(mat, (1,))
    a = np.zeros(problem.n)
    history = [(0.95, 0.3), (0.85, 0.3), (0.80, 2.0), (0.80, 20.0), (1.1, 0.1)]
    for lam, dt in history:
        pv = np.zeros((8, 3))
        pv[top, 2] = lam - 1.0
        res = solve_static(problem, pv, state_fe, dt, a0=a)
        a, state_fe = res.a, res.evaluation.state
        u = problem.displacement(a, pv)
        l_fe = 1.0 + u[problem.disc.points[:, 0] > 0.5, 0].mean()
        f = problem.nodal_forces(a, pv, state_fe, 0.0)
        l_mp, p_zz, state_mp = _lateral_stretch_free(mat, lam, state_mp, dt)
        # 1e-6 demanded; both routes solve to ~1e-10 (Newton rtol 1e-8 on the force scale)
        assert abs(l_fe - l_mp) < 1e-6 * l_mp
        # the top reaction is the nominal stress P_zz (unit cross-section)
        assert abs(f[top, 2].sum() - p_zz) < 1e-6 * abs(p_zz)
        # homogeneous: every Gauss point carries the material-point state
        if mat.n_branches:  # the FE stores the state point-first: (1, 8, N, 3, 3)
            fe_layout = np.moveaxis(state_fe, (2, 3, 4), (0, 1, 2))
            assert np.abs(fe_layout - state_mp[..., None]).max() < 1e-6


def _cantilever_tip(nx, nz, constitutive, load=1e-4):
    """Cantilever 10 x 1 x 1, clamped at x = 0, shear load on x = 10; tip deflection."""
    mesh = block_mesh(nx, 1, nz, lx=10.0)
    disc = discretise(mesh)
    X = disc.points
    prescribed = np.zeros(X.shape, dtype=bool)
    prescribed[X[:, 0] < 1e-12] = True
    prescribed[:, 1] = True  # plane strain in y keeps the test two-dimensional and cheap
    dofmap = dirichlet_dofmap(disc.conn, prescribed)
    problem = Problem.from_parts(disc, constitutive, dofmap)
    tip = X[:, 0] > 10 - 1e-12
    f_ext = np.zeros(problem.n)
    idx = dofmap.free_index[tip, 2]
    f_ext[idx] = -load / tip.sum()
    state = constitutive.initial_state((disc.n_elements, disc.n_quad))
    res = solve_static(problem, np.zeros(X.shape), state, f_ext=f_ext)
    u = problem.displacement(res.a, np.zeros(X.shape))
    return -u[tip, 2].mean()


def _plain_q1(mat):
    """Volumetric energy at every Gauss point (no mean dilatation): the locking element."""
    from smpvisco.mechanics import material as m

    def iso(F, state, dt, tangent):
        r = m.evaluate(mat, F, state, dt, volumetric=True, tangent=tangent)
        return r.P, r.A, r.state

    return Constitutive(
        iso,
        lambda J: 0.0 * J,
        lambda J: 0.0 * J,
        lambda shape: m.initial_state(mat, shape),
        mat.G_eq,
        mat.kappa,
    )


def test_mean_dilatation_removes_volumetric_locking():
    mat = ViscoelasticMaterial(1.0, 1.0e4, G=np.array([]), tau=np.array([]))  # kappa/G = 1e4
    md = constitutive_from_material(mat)
    reference = _cantilever_tip(80, 8, md)
    coarse_md = _cantilever_tip(20, 2, md)
    coarse_q1 = _cantilever_tip(20, 2, _plain_q1(mat))
    # Euler-Bernoulli, plane strain, incompressible: E' = 4 G, I = 1/12: d = 4 F L^3 / (E' ...)
    beam = 1e-4 * 10.0**3 / (3.0 * 4.0 * (1.0 / 12.0))
    assert abs(reference - beam) < 0.05 * beam  # shear deformation adds ~1 % at L/h = 10
    # Q1/P0 on 20 x 2 elements: within 15 % of the refined answer (coarse-mesh bending error)
    assert abs(coarse_md - reference) < 0.15 * reference
    # plain Q1 with kappa/G = 1e4 is stiffer by orders of magnitude
    assert coarse_q1 < 0.05 * reference


def _relative_residuals(strain=-0.01):
    """Relative residuals of Newton from zero to ``strain`` of the thickness in one step."""
    cell = build_unit_cell(CellGeometry(n_theta=4, n_radial=2))
    problem = Problem.build(cell, constitutive_from_material(RUBBER))
    state = initial_state(RUBBER, (cell.n_elements, 8))
    pv = problem.prescribed_values(strain * cell.geometry.thickness)
    options = SolverOptions(rtol=1e-16, atol=1e-16, max_iterations=9)
    res = newton(problem, np.zeros(problem.n), pv, state, 0.0, options=options)
    return np.array(res.residuals) / res.residuals[0]


# Round-off floor of the relative residual here: 2e-14..6e-14. Iterations landing below
# 1e-12 (20x above it) are round-off, not convergence, and are not judged.
FLOOR = 1e-12
QUADRATIC_CONSTANT_BOUND = 1e3


def _quadratic_constants(r):
    """r_k+1 / r_k^2 over the iterations whose result lies above the round-off floor.

    A consistent tangent gives r_k+1 ~ C r_k^2 with C set by the nonlinearity (~10-50 for
    this cell at -1 %); a tangent with a relative error d gives r_k+1 ~ d r_k, so the ratio
    grows like d / r_k and exceeds any fixed bound once r_k << d. Measured at -1 %: correct
    tangent max C = 54; geometric term -P F^-T halved: C = 2.5e6 on 1.4e-9 -> 4.9e-12
    (an error of ~3e-3 that the observed order of the last triple read as p = 2.3).
    """
    k = np.flatnonzero(r[1:] > FLOOR)
    return r[1:][k] / r[:-1][k] ** 2, r[:-1][k]


def test_newton_converges_quadratically():
    # -1 %: the largest one-step load from zero that the undamped Newton of this test
    # converges from (at -2 % it wanders); larger steps are taken by the stepping driver.
    constants, start = _quadratic_constants(_relative_residuals(-0.01))
    assert np.sum(start < 1e-3) >= 2, (constants, start)  # the asymptotic range is judged
    assert constants.max() < QUADRATIC_CONSTANT_BOUND, constants


def test_newton_rate_check_sees_a_halved_geometric_tangent(monkeypatch):
    """The rate check above fails on a deliberately wrong tangent: the geometric term
    -P_iL F^-1_Jk of the material tangent halved."""
    import types

    from smpvisco.mechanics import material_reference

    shim = types.ModuleType("numpy_with_halved_geometric_term")
    shim.__dict__.update(np.__dict__)

    def einsum(subscripts, *operands, **kwargs):
        out = np.einsum(subscripts, *operands, **kwargs)
        return 0.5 * out if subscripts == "...il,...jk->...ijkl" else out

    shim.einsum = einsum
    monkeypatch.setattr(material_reference, "np", shim)
    # the mutation is made in the NumPy reference route; the compiled kernel equals that
    # route to 1e-12 (tests/test_kernel.py), so the rate check judges both through it
    monkeypatch.setenv("SMPVISCO_MATERIAL_BACKEND", "numpy")
    constants, _ = _quadratic_constants(_relative_residuals(-0.01))
    assert constants.max() > QUADRATIC_CONSTANT_BOUND, constants


def test_branch_pruning_matches_full_evaluation():
    G = np.array([50.0, 30.0, 10.0, 5.0, 2.0, 1.0])
    tau = 10.0 ** np.array([12.0, 6.0, 2.0, -2.0, -8.0, -14.0])
    mat = ViscoelasticMaterial(0.1, 700.0, G, tau)
    full = constitutive_from_material(mat, prune=False)
    pruned = constitutive_from_material(mat)
    rng = np.random.default_rng(0)
    n = 50
    F = np.eye(3)[:, :, None] + 0.1 * rng.uniform(-1, 1, (3, 3, n))
    state = full.initial_state((n,))
    for dt in (1e-4, 1.0, 1e4):  # build a non-trivial history
        _, _, state = full.isochoric(F, state, dt, False)
        F = F + 0.03 * rng.uniform(-1, 1, (3, 3, n))
    for dt in (1e-12, 1.0, 1e12):  # each has frozen, active and relaxed branches
        P1, A1, s1 = full.isochoric(F, state, dt, True)
        P2, A2, s2 = pruned.isochoric(F, state, dt, True)
        # pruning errors are O(k_frozen) + O(1/k_relaxed) = O(1e-9) relative
        assert np.abs(P1 - P2).max() < 1e-7 * np.abs(P1).max()
        assert np.abs(A1 - A2).max() < 1e-7 * np.abs(A1).max()
        assert np.abs(s1 - s2).max() < 1e-7
