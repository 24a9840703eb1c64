"""The hand-written Q1/P0 kernels and scatter (fe.assembly, fe.periodic, fe.problem) against
scikit-fem's own forms and ``asm`` of the same weak form.

Independent route: scikit-fem interpolates the displacement, forms grad u, integrates
``LinearForm``/``BilinearForm`` with its own quadrature weights and DOF numbering, and sums
the element contributions itself; the element dilatation theta_e, the element volumes and
the vectors g_e = int_e J F^-T : grad v dV of the mean-dilatation term come from
scikit-fem too (one ``LinearForm`` per element, restricted by an indicator). Only the
material point (``Constitutive.isochoric``, tested in test_material.py) is shared. The
reduced system of ``Problem`` is compared through the elimination matrix T (u = T a + u_0)
built column by column from ``DofMap.expand``: r = T^T f, K = T^T K_full T.
"""

import numpy as np
import pytest
from skfem import Basis, BilinearForm, ElementHex1, ElementVector, LinearForm, asm

from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.fe.mesh import build_block_cell
from smpvisco.fe.problem import Problem
from smpvisco.mechanics.material import ViscoelasticMaterial

MAT = ViscoelasticMaterial(
    0.1, 700.0, G=np.array([5.0, 20.0, 40.0]), tau=np.array([1e3, 1.0, 1e-3])
)
# Both routes add the same O(100) Gauss-point terms in a different order: in double precision
# they differ by a few 1e-16 x the largest entry (measured 2e-15 for r, 3e-16 for K). 1e-13
# leaves a factor 50 for the summation order and fails for any error of the form (a missing
# factor, a wrong index, a wrong DOF map), which is O(1) relative.
RTOL = 1e-13


def _fields(problem, rng):
    """A non-trivial state: reduced unknowns of a smooth 3 % deformation plus noise, the top
    face pressed by 2 %, and material state after one viscous step from another one."""
    a = 0.03 * problem.length_scale * rng.standard_normal(problem.n)
    prescribed = problem.prescribed_values(-0.02 * problem.cell.geometry.thickness)
    state0 = problem.constitutive.initial_state((problem.disc.n_elements, problem.disc.n_quad))
    first = problem.evaluate(0.5 * a, prescribed, state0, 0.3, tangent=False)
    assert first.ok
    return a, prescribed, first.state


def _skfem_system(problem, u_nodal, state, dt_reduced):
    """Internal force vector and tangent of the mean-dilatation weak form, all by scikit-fem,
    in scikit-fem's DOF numbering; and that numbering of node n, component i."""
    mesh = problem.cell.mesh
    basis = Basis(mesh, ElementVector(ElementHex1()), intorder=3)
    c = problem.constitutive
    u = np.zeros(basis.N)
    u[basis.nodal_dofs.T.ravel()] = u_nodal.ravel()  # nodal_dofs: (3, n_nodes)
    F = np.eye(3)[:, :, None, None] + basis.interpolate(u).grad  # (3, 3, e, q)
    J = np.linalg.det(np.moveaxis(F, (0, 1), (-2, -1)))
    cof = J * np.moveaxis(np.linalg.inv(np.moveaxis(F, (0, 1), (-2, -1))), (-2, -1), (1, 0))
    volume = basis.dx.sum(axis=1)
    theta = (J * basis.dx).sum(axis=1) / volume
    p = c.pressure(theta)[:, None]
    dp = c.dpressure(theta)
    P_iso, A_iso, _ = c.isochoric(F, state, dt_reduced, True)
    P = P_iso + p * cof
    FiT = cof / J
    A = A_iso + p * J * (
        np.einsum("iJ...,kL...->iJkL...", FiT, FiT) - np.einsum("iL...,kJ...->iJkL...", FiT, FiT)
    )

    @LinearForm
    def internal(v, w):
        return np.einsum("iJ...,iJ...->...", w["P"], v.grad)

    @BilinearForm
    def material(du, v, w):
        return np.einsum("iJ...,iJkL...,kL...->...", v.grad, w["A"], du.grad)

    @LinearForm
    def dilatation(v, w):
        return w["on"] * np.einsum("iJ...,iJ...->...", w["cof"], v.grad)

    f = asm(internal, basis, P=P)
    K = asm(material, basis, A=A).toarray()
    K_dilatation = np.zeros_like(K)
    for e in range(mesh.nelements):
        on = np.zeros_like(basis.dx)
        on[e] = 1.0
        g = asm(dilatation, basis, cof=cof, on=on)
        K_dilatation += (dp[e] / volume[e]) * np.outer(g, g)
    return f, K + K_dilatation, basis.nodal_dofs.T, K_dilatation


def _elimination(problem, prescribed):
    """u = T a + u_0 (n_nodes * 3, n) from DofMap.expand, node-major."""
    u0 = problem.displacement(np.zeros(problem.n), prescribed).ravel()
    T = np.empty((u0.size, problem.n))
    for k in range(problem.n):
        e_k = np.zeros(problem.n)
        e_k[k] = 1.0
        T[:, k] = problem.displacement(e_k, prescribed).ravel() - u0
    return T


@pytest.mark.parametrize("in_plane", ["fixed", "free"])
def test_residual_and_tangent_equal_scikit_fem_asm(in_plane):
    rng = np.random.default_rng(7)
    cell = build_block_cell(n=2, size=1.0, thickness=0.5, layers=2, distortion=0.2, seed=4)
    problem = Problem.build(cell, constitutive_from_material(MAT), in_plane=in_plane)
    a, prescribed, state = _fields(problem, rng)
    dt = 0.7
    ev = problem.evaluate(a, prescribed, state, dt)
    assert ev.ok

    u = problem.displacement(a, prescribed)
    f_sk, K_sk, dof, K_dil = _skfem_system(problem, u, state, dt)
    order = dof.ravel()  # node-major (n, i) -> scikit-fem DOF
    f_full, K_full = f_sk[order], K_sk[np.ix_(order, order)]
    T = _elimination(problem, prescribed)
    r_ref, K_ref = T.T @ f_full, T.T @ K_full @ T

    assert np.abs(ev.r - r_ref).max() <= RTOL * np.abs(r_ref).max()
    K = ev.K.toarray()
    assert np.abs(K - K_ref).max() <= RTOL * np.abs(K_ref).max()
    # the comparison has teeth: the condensed mean-dilatation term is most of the tangent
    # (kappa / G ~ 10), so leaving it out or mis-scaling it would fail by far
    assert np.linalg.norm(K_dil) > 0.5 * np.linalg.norm(K_sk)


def test_scikit_fem_tangent_is_the_derivative_of_its_residual():
    """The weak form written for scikit-fem above is itself consistent: its tangent matches a
    central difference of its residual (h = 1e-6, error O(h^2) ~ 1e-10 relative, round-off
    ~1e-16 / h ~ 1e-10: 1e-6 leaves a margin)."""
    rng = np.random.default_rng(3)
    cell = build_block_cell(n=1, size=1.0, thickness=0.5, layers=1, distortion=0.0)
    problem = Problem.build(cell, constitutive_from_material(MAT), in_plane="fixed")
    a, prescribed, state = _fields(problem, rng)
    u = problem.displacement(a, prescribed)
    _, K, dof, _ = _skfem_system(problem, u, state, 0.7)
    direction = rng.standard_normal(u.shape)
    h = 1e-6
    f_plus = _skfem_system(problem, u + h * direction, state, 0.7)[0]
    f_minus = _skfem_system(problem, u - h * direction, state, 0.7)[0]
    d = np.zeros(K.shape[0])
    d[dof.ravel()] = direction.ravel()
    fd = (f_plus - f_minus) / (2 * h)
    assert np.abs(fd - K @ d).max() <= 1e-6 * np.abs(K @ d).max()
