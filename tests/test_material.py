"""Tests of the finite-deformation viscoelastic material (eqs. 1-2).

Reference solutions are analytic (linear viscoelasticity, incompressible neo-Hookean,
pure dilatation) or independent routes (central finite differences of P, a direct
eigen-decomposition of the returned state); none is copied from this code's output.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from smpvisco.mechanics.material import (
    ViscoelasticMaterial,
    dpressure_dJ,
    evaluate,
    initial_state,
    pressure,
)

RNG = np.random.default_rng(20150101)


def rotation(rng):
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def fd_tangent(mat, F, state, dt, volumetric=True, h=1e-6):
    """Central differences of P: truncation O(h^2) ~ 1e-12, round-off ~ 1e-16 / h ~ 1e-10."""
    A = np.zeros((3, 3, 3, 3) + F.shape[2:])
    for k in range(3):
        for L in range(3):
            Fp, Fm = F.copy(), F.copy()
            Fp[k, L] += h
            Fm[k, L] -= h
            Pp = evaluate(mat, Fp, state, dt, volumetric, tangent=False).P
            Pm = evaluate(mat, Fm, state, dt, volumetric, tangent=False).P
            A[:, :, k, L] = (Pp - Pm) / (2 * h)
    return A


def uniaxial_cauchy(mat, lam, state, dt):
    """Axial Cauchy stress of F = diag(lam, mu, mu) with sigma_22 = 0, mu by bracketing."""

    def lateral(mu):
        return evaluate(mat, np.diag([lam, mu, mu]), state, dt, tangent=False).cauchy[1, 1]

    mu = brentq(lateral, 0.3 / np.sqrt(lam), 3.0 / np.sqrt(lam), xtol=1e-15, rtol=1e-15)
    return evaluate(mat, np.diag([lam, mu, mu]), state, dt, tangent=False).cauchy[0, 0], mu


# ------------------------------------------------------------------------------------------


def test_from_prony_reads_the_card_and_rejects_bad_input():
    card = {"G_eq": 0.087, "kappa": 744.4, "G": [1.0, 2.0], "tau": [10.0, 0.1], "E_eq": 0.26}
    mat = ViscoelasticMaterial.from_prony(card)
    assert mat.n_branches == 2 and mat.G_eq == 0.087 and mat.kappa == 744.4
    np.testing.assert_array_equal(mat.tau, [10.0, 0.1])
    with pytest.raises(KeyError, match="kappa"):
        ViscoelasticMaterial.from_prony({"G_eq": 1.0, "G": [1.0], "tau": [1.0]})
    with pytest.raises(ValueError, match="tau"):
        ViscoelasticMaterial(G_eq=1.0, kappa=1.0, G=np.array([1.0]), tau=np.array([0.0]))
    with pytest.raises(ValueError, match="equal length"):
        ViscoelasticMaterial(G_eq=1.0, kappa=1.0, G=np.array([1.0, 2.0]), tau=np.array([1.0]))


def test_pressure_of_a_pure_dilatation():
    mat = ViscoelasticMaterial(G_eq=0.3, kappa=50.0, G=np.array([2.0]), tau=np.array([1.0]))
    for J in (0.9, 1.0, 1.2):
        F = J ** (1 / 3) * np.eye(3)
        r = evaluate(mat, F, initial_state(mat, ()), 0.7)
        # a pure dilatation has no isochoric part: sigma = p(J) 1 exactly (round-off only)
        np.testing.assert_allclose(r.cauchy, pressure(mat, J) * np.eye(3), atol=1e-12)
        assert pressure(mat, J) == pytest.approx(50.0 * (J * J - 1) / (2 * J), rel=1e-14)
        h = 1e-6
        fd = (pressure(mat, J + h) - pressure(mat, J - h)) / (2 * h)
        assert dpressure_dJ(mat, J) == pytest.approx(fd, rel=1e-8)  # O(h^2) truncation


def test_initial_state_shape_and_identity():
    mat = ViscoelasticMaterial(G_eq=1.0, kappa=1.0, G=np.ones(3), tau=np.ones(3))
    s = initial_state(mat, (4, 2))
    assert s.shape == (3, 3, 3, 4, 2)
    np.testing.assert_array_equal(s[:, :, :, 1, 1], np.broadcast_to(np.eye(3), (3, 3, 3)))
    assert initial_state(mat, ()).shape == (3, 3, 3)
    assert initial_state(mat, 5).shape == (3, 3, 3, 5)


# --- small strain: linear viscoelasticity --------------------------------------------------


def test_step_shear_relaxation_is_the_backward_euler_solution_of_linear_viscoelasticity():
    """Simple shear gamma held fixed: each step multiplies the branch stress by 1/(1 + dt/tau).

    At gamma = 1e-6 finite-strain corrections are O(gamma^2) = 1e-12 relative.
    """
    G_eq, G, tau = 0.4, np.array([3.0, 1.0]), np.array([2.0, 0.05])
    mat = ViscoelasticMaterial(G_eq=G_eq, kappa=100.0, G=G, tau=tau)
    gamma = 1e-6
    F = np.eye(3)
    F[0, 1] = gamma
    r = evaluate(mat, F, initial_state(mat, ()), 0.0)
    assert r.cauchy[0, 1] / gamma == pytest.approx(G_eq + G.sum(), rel=1e-9)
    dt, state = 0.01, r.state
    for n in range(1, 41):
        r = evaluate(mat, F, state, dt, tangent=False)
        state = r.state
        expected = G_eq + np.sum(G * (1 + dt / tau) ** (-n))
        assert r.cauchy[0, 1] / gamma == pytest.approx(expected, rel=1e-9)


def test_shear_ramp_converges_first_order_to_the_exact_linear_solution():
    """Constant-rate shear: sigma = G_eq r t + G r tau (1 - exp(-t/tau)) (exact, linear).

    Backward Euler is first order: the error at t = 2 tau must halve with the step.
    """
    G_eq, G, tau, rate = 0.2, 5.0, 1.0, 1e-5
    mat = ViscoelasticMaterial(G_eq=G_eq, kappa=500.0, G=np.array([G]), tau=np.array([tau]))
    errors = []
    for n_steps in (100, 200):
        dt = 2 * tau / n_steps
        state = initial_state(mat, ())
        t = np.arange(1, n_steps + 1) * dt
        sigma = np.empty(n_steps)
        for i, ti in enumerate(t):
            F = np.eye(3)
            F[0, 1] = rate * ti
            r = evaluate(mat, F, state, dt, tangent=False)
            state = r.state
            sigma[i] = r.cauchy[0, 1]
        exact = G_eq * rate * t + G * rate * tau * (1 - np.exp(-t / tau))
        errors.append(np.max(np.abs(sigma - exact)) / np.max(exact))
    # leading BE error for the branch ~ dt/(2 tau) of its stress: 1e-2 * 5/5.4 ~ 5e-3 at 100
    assert errors[0] < 6e-3
    assert 0.45 < errors[1] / errors[0] < 0.55


# --- large strain: elastic limits ------------------------------------------------------------


@pytest.mark.parametrize("lam", [0.7, 1.5, 2.2])
def test_uniaxial_neo_hookean_limits(lam):
    """Frozen branches: G = G_eq + sum G_i; relaxed: G = G_eq; sigma = G (lam^2 - 1/lam).

    kappa / G = 1e4: the compressible correction is O(G / kappa) = 1e-4 relative.
    """
    G_eq, G = 0.5, np.array([1.0, 2.5, 0.5])
    tau = np.array([1e3, 1.0, 1e-3])
    G_tot = G_eq + G.sum()
    mat = ViscoelasticMaterial(G_eq=G_eq, kappa=1e4 * G_tot, G=G, tau=tau)
    virgin = initial_state(mat, ())
    closed = lam**2 - 1 / lam
    for dt, modulus in (
        (0.0, G_tot),
        (1e-20 * tau.min(), G_tot),
        (np.inf, G_eq),
        (1e20 * tau.max(), G_eq),
    ):
        sigma, mu = uniaxial_cauchy(mat, lam, virgin, dt)
        assert sigma == pytest.approx(modulus * closed, rel=3e-4)
        assert mu == pytest.approx(lam**-0.5, rel=3e-4)  # incompressible lateral stretch


# --- objectivity -------------------------------------------------------------------------------


def test_objectivity_superposed_rotation():
    mat = ViscoelasticMaterial(
        G_eq=0.3, kappa=20.0, G=np.array([2.0, 1.0, 4.0]), tau=np.array([1.0, 1e-3, 1e3])
    )
    F0 = np.eye(3) + 0.3 * RNG.standard_normal((3, 3))
    state = evaluate(mat, F0, initial_state(mat, ()), 0.8).state
    F = np.eye(3) + 0.35 * RNG.standard_normal((3, 3))
    assert np.linalg.det(F) > 0
    Q = rotation(RNG)
    r = evaluate(mat, F, state, 0.5)
    rq = evaluate(mat, Q @ F, state, 0.5)
    # round-off level: everything is O(1e1), eigen-decompositions cost ~1e-14 each
    np.testing.assert_allclose(rq.kirchhoff, Q @ r.kirchhoff @ Q.T, atol=1e-11)
    np.testing.assert_allclose(rq.P, Q @ r.P, atol=1e-11)
    np.testing.assert_allclose(rq.state, r.state, atol=1e-12)  # referential: unchanged
    np.testing.assert_allclose(
        rq.branch_kirchhoff, np.einsum("ia,nab,jb->nij", Q, r.branch_kirchhoff, Q), atol=1e-11
    )
    np.testing.assert_allclose(rq.A, np.einsum("ia,kc,aJcL->iJkL", Q, Q, r.A), atol=1e-9)
    for k in (1, 2, 3):  # invariants of the Kirchhoff stress
        assert np.trace(np.linalg.matrix_power(rq.kirchhoff, k)) == pytest.approx(
            np.trace(np.linalg.matrix_power(r.kirchhoff, k)), rel=1e-11
        )


# --- consistent tangent ------------------------------------------------------------------------


TANGENT_MAT = ViscoelasticMaterial(
    G_eq=0.2, kappa=5.0, G=np.array([1.5, 2.0, 0.7]), tau=np.array([1.0, 1e8, 1e-8])
)


def _tangent_cases():
    mat = TANGENT_MAT
    virgin = initial_state(mat, ())
    rng = np.random.default_rng(7)
    history = evaluate(mat, np.eye(3) + 0.25 * rng.standard_normal((3, 3)), virgin, 2.0).state
    general = np.eye(3) + 0.3 * rng.standard_normal((3, 3))
    uni = np.diag([1.4, 0.85, 0.85])
    near = np.diag([1.4, 0.85, 0.85 * (1 + 3e-9)])  # below the equal-eigenvalue switch
    near2 = np.diag([1.4, 0.85, 0.85 * (1 + 3e-7)])  # above it
    rotated = rotation(rng) @ uni
    return [
        ("general, history", general, history),
        ("general, virgin", general, virgin),
        ("uniaxial, repeated eigenvalues", uni, virgin),
        ("nearly repeated 3e-9", near, virgin),
        ("nearly repeated 3e-7", near2, virgin),
        ("rotated uniaxial", rotated, virgin),
        ("identity, all equal", np.eye(3), virgin),
        ("identity with history", np.eye(3), history),
    ]


@pytest.mark.parametrize("volumetric", [True, False])
@pytest.mark.parametrize("case", _tangent_cases(), ids=lambda c: c[0])
def test_consistent_tangent_matches_finite_differences(case, volumetric):
    """dt = 2 gives k = dt/(2 tau) = 1, 1e-8 and 1e8 for the three branches."""
    _, F, state = case
    r = evaluate(TANGENT_MAT, F, state, 2.0, volumetric)
    A_fd = fd_tangent(TANGENT_MAT, F, state, 2.0, volumetric)
    # FD error ~1e-10 (see fd_tangent); the brief's bound is 1e-6
    assert np.max(np.abs(r.A - A_fd)) / np.max(np.abs(A_fd)) < 1e-6


@pytest.mark.parametrize("k", [1e-20, 1e-8, 1.0, 1e8, 1e20])
def test_tangent_of_a_single_branch_at_extreme_k(k):
    """Branch-only material (G_eq = kappa = 0) so that the branch part is not masked."""
    mat = ViscoelasticMaterial(G_eq=0.0, kappa=0.0, G=np.array([1.0]), tau=np.array([1.0]))
    F = np.eye(3) + 0.3 * np.random.default_rng(3).standard_normal((3, 3))
    state = evaluate(mat, np.diag([1.2, 0.9, 0.95]), initial_state(mat, ()), 0.3).state
    r = evaluate(mat, F, state, 2 * k, volumetric=False)
    A_fd = fd_tangent(mat, F, state, 2 * k, volumetric=False)
    scale = np.max(np.abs(A_fd))
    assert scale > 0
    # at k = 1e20 the stress is ~1e-20: FD round-off is then relative to P itself, still tiny
    assert np.max(np.abs(r.A - A_fd)) / scale < 1e-6


def test_vectorised_evaluation_equals_pointwise():
    mat = TANGENT_MAT
    shape = (2, 3)
    rng = np.random.default_rng(11)
    F = np.eye(3)[:, :, None, None] + 0.2 * rng.standard_normal((3, 3) + shape)
    dt = np.array([0.0, 1e-3, 1.0])  # broadcast along the last axis
    state = initial_state(mat, shape)
    r = evaluate(mat, F, state, dt)
    for i in range(2):
        for j in range(3):
            rp = evaluate(mat, F[:, :, i, j], state[:, :, :, i, j], dt[j])
            np.testing.assert_allclose(r.P[:, :, i, j], rp.P, rtol=1e-12, atol=1e-13)
            np.testing.assert_allclose(r.A[..., i, j], rp.A, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(r.state[..., i, j], rp.state, rtol=1e-12, atol=1e-14)


# --- extreme steps, the discrete flow rule, dissipation ----------------------------------------


def test_extreme_steps_reach_the_exact_limits():
    mat = ViscoelasticMaterial(
        G_eq=0.1, kappa=30.0, G=np.array([1.0, 3.0]), tau=np.array([1e-3, 1e4])
    )
    rng = np.random.default_rng(5)
    state = evaluate(
        mat, np.eye(3) + 0.3 * rng.standard_normal((3, 3)), initial_state(mat, ()), 0.1
    ).state
    F = np.eye(3) + 0.4 * rng.standard_normal((3, 3))
    J = np.linalg.det(F)
    frozen = evaluate(mat, F, state, 0.0)
    np.testing.assert_allclose(frozen.state, state, atol=1e-13)  # b_e = b_e^tr exactly
    tiny = evaluate(mat, F, state, 1e-20 * 1e-3)
    np.testing.assert_allclose(tiny.P, frozen.P, rtol=1e-12, atol=1e-12)
    relaxed = evaluate(mat, F, state, np.inf)
    huge = evaluate(mat, F, state, 1e20 * 1e4)
    np.testing.assert_allclose(huge.P, relaxed.P, rtol=1e-12, atol=1e-12)
    # fully relaxed: dev(b_bar_e) = 0, i.e. C_v^-1 = J^(2/3) C^-1, no branch stress
    C_inv = np.linalg.inv(F.T @ F)
    for n in range(2):
        np.testing.assert_allclose(relaxed.state[n], J ** (2 / 3) * C_inv, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(relaxed.branch_kirchhoff, 0.0, atol=1e-13)
    for r in (frozen, tiny, relaxed, huge):  # only the isochoric part flows
        np.testing.assert_allclose(np.linalg.det(np.moveaxis(r.state, 0, 0)), 1.0, rtol=1e-12)


def test_returned_state_satisfies_the_discrete_flow_rule_for_k_from_1e_minus_30_to_1e30():
    """Independent check of the return map at large strain for 61 decades of dt/tau.

    From the returned C_v^-1: b_e = F C_v^-1 F^T must be coaxial with b_e^tr, and its
    log strains must satisfy eps + k dev(exp(2 dev eps)) = eps_tr (residual / (1 + k)).
    """
    mat = ViscoelasticMaterial(G_eq=0.0, kappa=1.0, G=np.array([1.0]), tau=np.array([0.5]))
    k = np.logspace(-30, 30, 61)
    n = k.size
    F = np.zeros((3, 3, n))
    F[...] = np.diag([2.5, 0.7, 0.5])[:, :, None]
    F[0, 1] = 0.8
    state = initial_state(mat, (n,))
    r = evaluate(mat, F, state, 2 * 0.5 * k, tangent=False)
    for i in range(n):
        Fi = F[:, :, i]
        b_tr = Fi @ Fi.T
        b_e = Fi @ r.state[0, :, :, i] @ Fi.T
        x, vec = np.linalg.eigh(b_tr)
        lam_e = np.einsum("ia,ij,ja->a", vec, b_e, vec)
        np.testing.assert_allclose(vec.T @ b_e @ vec, np.diag(lam_e), atol=1e-10 * lam_e.max())
        eps_tr, eps = 0.5 * np.log(x), 0.5 * np.log(lam_e)
        e = eps - eps.mean()
        z = np.exp(2 * e)
        res = (eps + k[i] * (z - z.mean()) - eps_tr) / (1 + k[i])
        assert np.max(np.abs(res)) < 1e-10
        assert eps.sum() == pytest.approx(eps_tr.sum(), abs=1e-12)


def test_non_negative_dissipation_over_a_closed_cycle():
    """Stretch-and-shear cycle back to F = 1: W = int P:dF >= Psi_end >= 0, and each branch's
    incremental dissipation sum_a tau_a (eps_tr,a - eps_a) >= 0 at every step."""
    G = np.array([1.0, 2.0, 0.5])
    tau = np.array([0.1, 1.0, 10.0])
    mat = ViscoelasticMaterial(G_eq=0.2, kappa=50.0, G=G, tau=tau)
    n_steps, period = 400, 4.0
    t = np.linspace(0, period, n_steps + 1)
    s = np.sin(np.pi * t / period) ** 2  # 0 -> 1 -> 0
    state = initial_state(mat, ())
    P_prev, F_prev = np.zeros((3, 3)), np.eye(3)
    work = 0.0
    dt = t[1] - t[0]
    for si in s[1:]:
        F = np.diag([1 + 0.6 * si, 1 / np.sqrt(1 + 0.6 * si), 1 / np.sqrt(1 + 0.6 * si)])
        F[0, 1] = 0.4 * si
        r = evaluate(mat, F, state, dt, tangent=False)
        for i in range(G.size):
            x, vec = np.linalg.eigh(F @ state[i] @ F.T)
            b_e = F @ r.state[i] @ F.T
            eps_tr = 0.5 * np.log(x)
            eps = 0.5 * np.log(np.einsum("ia,ij,ja->a", vec, b_e, vec))
            tau_p = np.einsum("ia,ij,ja->a", vec, r.branch_kirchhoff[i], vec)
            assert np.dot(tau_p, eps_tr - eps) >= -1e-14
        work += np.sum(0.5 * (r.P + P_prev) * (F - F_prev))  # trapezoid, O(dt^2)
        P_prev, F_prev, state = r.P, F, r.state
    np.testing.assert_allclose(F_prev, np.eye(3), atol=1e-12)
    psi_end = sum(
        0.5 * G[i] * (np.trace(state[i]) * np.linalg.det(state[i]) ** (-1 / 3) - 3)
        for i in range(G.size)
    )
    assert psi_end >= 0
    # the trapezoid error of W is ~1e-5 of W here; the dissipation is ~10 % of W
    assert work > psi_end + 1e-3 * abs(work)


def test_bad_input_is_rejected():
    mat = ViscoelasticMaterial(G_eq=1.0, kappa=1.0, G=np.ones(1), tau=np.ones(1))
    state = initial_state(mat, ())
    with pytest.raises(ValueError, match="det F"):
        evaluate(mat, np.diag([1.0, 1.0, -1.0]), state, 1.0)
    with pytest.raises(ValueError, match="dt_reduced"):
        evaluate(mat, np.eye(3), state, -1.0)
    with pytest.raises(ValueError, match="state"):
        evaluate(mat, np.eye(3), initial_state(mat, (2,)), 1.0)


def test_no_branches_is_compressible_neo_hookean():
    """N = 0 (the FE solver evaluates sub-materials): tau = G dev(b_bar) + kappa/2 (J^2 - 1) 1."""
    mat = ViscoelasticMaterial(G_eq=0.7, kappa=9.0, G=np.array([]), tau=np.array([]))
    F = np.eye(3) + 0.3 * np.random.default_rng(2).standard_normal((3, 3))
    J = np.linalg.det(F)
    b_bar = J ** (-2 / 3) * F @ F.T
    expected = 0.7 * (b_bar - np.trace(b_bar) / 3 * np.eye(3)) + 4.5 * (J * J - 1) * np.eye(3)
    r = evaluate(mat, F, initial_state(mat, ()), 1.0)
    np.testing.assert_allclose(r.kirchhoff, expected, atol=1e-12)  # round-off
    assert r.state.shape == (0, 3, 3)
    A_fd = fd_tangent(mat, F, initial_state(mat, ()), 1.0)
    assert np.max(np.abs(r.A - A_fd)) / np.max(np.abs(A_fd)) < 1e-6
