"""NumPy reference route of the material update: return map, stress, state and tangent.

The material of :mod:`smpvisco.mechanics.material` integrated over one step for all points
at once with vectorised NumPy (``np.linalg.eigh`` per branch and point, the local Newton
iterated until the slowest point has converged). It is the reference the compiled kernel
(:mod:`smpvisco.mechanics.kernel`) is tested against, and the route of
``material.evaluate(..., backend="numpy")``.

Integrator (exponential map = backward Euler in principal logarithmic elastic strains):
the trial elastic left Cauchy-Green tensor b_e^tr = F C_v,n^(-1) F^T is eigen-decomposed,
eps_tr = 1/2 ln(lambda_tr^2), and with k_i = dt_reduced / (2 tau_i),
dt_reduced = integral dt / a(T) over the step,

    eps + k_i * dev(tau_i(eps)) / G_i = eps_tr,        dev(tau_i)/G_i = dev(exp(2 dev eps)).

The trace of eps is preserved exactly; the deviatoric part e = dev(eps) is solved by Newton
in a 2-D orthonormal basis of the deviatoric plane with the residual divided by (1 + k):

    r(e) = w (e - e_tr) + kw dev(exp(2e)),   w = 1/(1+k),  kw = k/(1+k),

whose Jacobian w I + 2 kw Q^T diag(exp(2e)) Q is well conditioned for every k in [0, inf]
(k = 0: frozen branch, b_e = b_e^tr; k = inf: fully relaxed branch, dev(tau_i) = 0).
dev(exp(2e)) is computed with expm1 so that tiny elastic strains (k ~ 1e20) keep full
precision. Then b_e = sum_a exp(2 eps_a) n_a n_a^T and C_v,n+1^(-1) = F^-1 b_e F^-T.

Consistent tangent A = dP/dF, P = tau F^-T (first Piola-Kirchhoff). Each branch's Kirchhoff
stress is an isotropic function of b_e^tr (the equilibrium branch is the same function with
k = 0 and C_v^-1 = 1). With principal values tau_a(x), x_a = lambda_tr,a^2, n_a the eigenvectors,
f_a = F^-1 n_a and M_ab = n_a (x) f_b, the identity F^-1 b_e^tr n_a = x_a f_a gives

    dtau_im/dF_kL F^-1_Jm = sum_ab c_ab M_aa,iJ M_bb,kL
                           + sum_(a!=b) theta_ab (x_b M_ab,iJ M_ab,kL + x_a M_ab,iJ M_ba,kL),

    c_ab = dtau_a/deps_tr,b   (algorithmic moduli, from the inverse of the local Newton Jacobian)
    theta_ab = (tau_a - tau_b)/(x_a - x_b),  or its limit
               1/2 (d_aa - d_ab - d_ba + d_bb), d_ab = c_ab/(2 x_b), for nearly equal x_a, x_b

and A_iJkL = that + kappa J^2 F^-1_Ji F^-1_Lk (volumetric) - P_iL F^-1_Jk.


Arrays are point-first here: F (n, 3, 3), C_v^-1 (n, N, 3, 3), dt (n,); the tangent
(n, 3, 3, 3, 3) with A[p, i, J, k, L] = dP_iJ / dF_kL.
"""

from __future__ import annotations

import numpy as np

# Orthonormal basis of the deviatoric plane {v in R^3 : sum v = 0}: columns q1, q2.
_Q = np.array(
    [
        [1.0 / np.sqrt(2.0), 1.0 / np.sqrt(6.0)],
        [-1.0 / np.sqrt(2.0), 1.0 / np.sqrt(6.0)],
        [0.0, -2.0 / np.sqrt(6.0)],
    ]
)
_PDEV = np.eye(3) - 1.0 / 3.0
# Local Newton: the update is accepted as converged when every |delta e| < STEP_TOL; Newton
# converges quadratically, so the error after that update is ~STEP_TOL^2, far below the
# 1e-6 finite-difference checks. A step limit keeps the exponential from overshooting.
STEP_TOL = 1e-10
MAX_STEP = 0.5
MAX_ITER = 60
# Relative eigenvalue gap below which theta_ab uses the equal-eigenvalue limit; both routes
# then have a relative error of about this size (round-off / truncation balance at sqrt(eps)).
EQUAL_EIG_RTOL = 1e-8


def _weights(k):
    """w = 1/(1+k), kw = k/(1+k), exact in both limits k -> 0 and k -> inf."""
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        w = 1.0 / (1.0 + k)
        kw = np.where(k < 1.0, k * w, 1.0 / (1.0 + 1.0 / k))
    return w, kw


def _dev_expm1(e):
    """dev(exp(2e)) with full precision for tiny e (e is deviatoric, last axis = 3)."""
    em = np.expm1(2.0 * e)
    return em - em.mean(axis=-1, keepdims=True)


# Q^T diag(z) Q = z @ _QQ gives the entries (S00, S01, S11) of the symmetric 2x2 matrix.
_QQ = np.stack([_Q[:, 0] * _Q[:, 0], _Q[:, 0] * _Q[:, 1], _Q[:, 1] * _Q[:, 1]], axis=1)


def _jacobian_inverse(z, w, kw):
    """Inverse of the normalised 2-D Jacobian w I + 2 kw Q^T diag(z) Q, as (..., 2, 2)."""
    S = z @ _QQ
    a = w + 2.0 * kw * S[..., 0]
    b = 2.0 * kw * S[..., 1]
    d = w + 2.0 * kw * S[..., 2]
    det = a * d - b * b
    inv = np.empty(z.shape[:-1] + (2, 2))
    inv[..., 0, 0] = d / det
    inv[..., 0, 1] = -b / det
    inv[..., 1, 0] = -b / det
    inv[..., 1, 1] = a / det
    return inv


def _return_map(e_tr, k):
    """Solve w (e - e_tr) + kw dev(exp(2e)) = 0 for deviatoric e; all points at once.

    e_tr: (..., 3) deviatoric trial log strains; k: (...) broadcastable.
    Returns e (..., 3), the inverse of the normalised 2-D Jacobian (..., 2, 2) and w (...).
    """
    w, kw = _weights(k)
    wv, kwv = w[..., None], kw[..., None]
    # Linearised solution (exact at small strain and in both limits) as the starting point.
    with np.errstate(over="ignore", invalid="ignore"):
        d = (e_tr @ _Q) / (1.0 + 2.0 * np.asarray(k)[..., None])
    d = np.where(np.isfinite(d), d, 0.0)
    for _ in range(MAX_ITER):
        e = d @ _Q.T
        em = np.expm1(2.0 * e)  # keeps full precision of dev(exp(2e)) for tiny e
        z = 1.0 + em
        r = (wv * (e - e_tr) + kwv * (em - em.mean(axis=-1, keepdims=True))) @ _Q
        inv = _jacobian_inverse(z, w, kw)
        delta = -(inv @ r[..., None])[..., 0]
        biggest = np.max(np.abs(delta), axis=-1, keepdims=True)
        if np.any(biggest > MAX_STEP):
            delta = np.where(
                biggest > MAX_STEP, delta * (MAX_STEP / np.maximum(biggest, 1e-300)), delta
            )
        d = d + delta
        if np.all(biggest <= STEP_TOL):
            break
    else:
        worst = float(np.max(biggest))
        raise RuntimeError(
            f"material return map did not converge in {MAX_ITER} Newton iterations "
            f"(largest remaining log-strain update {worst:.3e}); check F and dt_reduced"
        )
    e = d @ _Q.T
    return e, _jacobian_inverse(np.exp(2.0 * e), w, kw), w


# Points are processed in chunks of this size: the per-branch work arrays of a chunk stay in
# cache (measured ~2x faster than one pass over 4096 points with 28 branches).
_CHUNK = 256


def evaluate_chunked(mat, points, volumetric, tangent):
    """The NumPy route over chunks of _CHUNK points; points = (F, C_v^-1, dt) point-first."""
    Fp, Cv, dtp = points
    if Fp.shape[0] <= _CHUNK:
        return evaluate_points(mat, Fp, Cv, dtp, volumetric, tangent)
    chunks = [
        evaluate_points(
            mat,
            Fp[i : i + _CHUNK],
            Cv[i : i + _CHUNK],
            dtp[i : i + _CHUNK],
            volumetric,
            tangent,
        )
        for i in range(0, Fp.shape[0], _CHUNK)
    ]
    return [
        None if chunks[0][j] is None else np.concatenate([c[j] for c in chunks])
        for j in range(len(chunks[0]))
    ]


def evaluate_points(mat, Fp, Cv, dt, volumetric, tangent):
    """Kernel on point-first arrays: Fp (n, 3, 3), Cv (n, N, 3, 3), dt (n,)."""
    n_pts = Fp.shape[0]
    J = np.linalg.det(Fp)
    if np.any(~(J > 0)):
        raise ValueError(f"det F must be positive; smallest value {np.min(J):.3e}")
    Finv = np.linalg.inv(Fp)

    # Branch 0 is the equilibrium branch: same isotropic function with k = 0, C_v^-1 = 1.
    Cv_all = np.empty((n_pts, mat.n_branches + 1, 3, 3))
    Cv_all[:, 0] = np.eye(3)
    Cv_all[:, 1:] = Cv
    G_all = np.concatenate([[mat.G_eq], mat.G])
    k_all = np.zeros((n_pts, mat.n_branches + 1))
    with np.errstate(invalid="ignore"):
        k_all[:, 1:] = dt[:, None] / (2.0 * mat.tau)

    Fb = Fp[:, None, :, :]
    b_tr = Fb @ Cv_all @ np.swapaxes(Fb, -1, -2)
    b_tr = 0.5 * (b_tr + np.swapaxes(b_tr, -1, -2))
    x, n = np.linalg.eigh(b_tr)  # x (n, N+1, 3), n[..., :, a] = eigenvector a
    if np.any(~(x > 0)):
        raise ValueError("trial elastic left Cauchy-Green tensor is not positive definite")
    eps_tr = 0.5 * np.log(x)
    eps_mean = eps_tr.mean(axis=-1, keepdims=True)
    e_tr = eps_tr - eps_mean

    e, jac_inv, w = _return_map(e_tr, k_all)
    tau_p = G_all[:, None] * _dev_expm1(e)  # principal Kirchhoff stresses (n, N+1, 3)

    nT = np.swapaxes(n, -1, -2)
    tau_br = (n * tau_p[..., None, :]) @ nT  # (n, N+1, 3, 3)
    tau_total = tau_br.sum(axis=1)
    if volumetric:
        tau_total = tau_total + (0.5 * mat.kappa * (J * J - 1.0))[:, None, None] * np.eye(3)
    P = tau_total @ np.swapaxes(Finv, -1, -2)

    # Updated viscous state of the N non-equilibrium branches.
    eps_new = e[:, 1:, :] + eps_mean[:, 1:, :]
    b_e = (n[:, 1:, :, :] * np.exp(2.0 * eps_new)[..., None, :]) @ nT[:, 1:, :, :]
    Fi = Finv[:, None, :, :]
    Cv_new = Fi @ b_e @ np.swapaxes(Fi, -1, -2)
    Cv_new = 0.5 * (Cv_new + np.swapaxes(Cv_new, -1, -2))

    A = None
    if tangent:
        A = _tangent(
            mat,
            G_all,
            spectral=(x, n, e, jac_inv, w, tau_p),
            kinematics=(Finv, J, P),
            volumetric=volumetric,
        )
    return P, A, tau_total, Cv_new, tau_br[:, 1:], J


# The three unordered eigenvalue pairs (a, b), a < b; theta_ab = theta_ba.
_PAIRS_A = np.array([0, 0, 1])
_PAIRS_B = np.array([1, 2, 2])


def _tangent(mat, G_all, *, spectral, kinematics, volumetric):
    """Consistent tangent dP/dF, layout (*shape, 3, 3, 3, 3); see the module docstring.

    spectral = (x, n, e, jac_inv, w, tau_p) of all branches, kinematics = (F^-1, J, P).
    """
    x, n, e, jac_inv, w, tau_p = spectral
    Finv, J, P = kinematics
    z = np.exp(2.0 * e)
    # c = dtau/deps_tr = G * 2 Pdev Z Q * (w Kn^-1) Q^T
    dbeta = 2.0 * _PDEV * z[..., None, :]  # (..., 3, 3): Pdev @ diag(z)
    c = (G_all[:, None, None] * w[..., None, None]) * (dbeta @ _Q @ jac_inv @ _Q.T)
    d = c / (2.0 * x[..., None, :])  # dtau_a / dx_b

    # theta_ab for the three pairs a < b
    a, b = _PAIRS_A, _PAIRS_B
    xa, xb = x[..., a], x[..., b]
    gap = xa - xb
    close = np.abs(gap) <= EQUAL_EIG_RTOL * np.maximum(xa, xb)
    limit = 0.5 * (d[..., a, a] + d[..., b, b] - d[..., a, b] - d[..., b, a])
    with np.errstate(divide="ignore", invalid="ignore"):
        divided = (tau_p[..., a] - tau_p[..., b]) / gap
    theta = np.where(close, limit, divided)  # (..., nb, 3)

    nT = np.swapaxes(n, -1, -2)  # nT[..., a, i] = n_a,i
    fT = np.swapaxes(Finv[..., None, :, :] @ n, -1, -2)  # fT[..., a, J] = (F^-1 n_a)_J
    lead = x.shape[:-2]
    nb = x.shape[-2]
    # M_ab = n_a (x) f_b as 9-vectors, for the diagonal (a = b) and the three pairs a < b
    Mdiag = (nT[..., :, :, None] * fT[..., :, None, :]).reshape(lead + (nb, 3, 9))
    Mab = (nT[..., a, :, None] * fT[..., b, None, :]).reshape(lead + (nb, 3, 9))
    Mba = (nT[..., b, :, None] * fT[..., a, None, :]).reshape(lead + (nb, 3, 9))

    # A = sum_n [ Mdiag^T c Mdiag + sum_(a<b) theta (M_ab + M_ba) (x) (x_b M_ab + x_a M_ba) ]
    # (the ordered pairs (a, b) and (b, a) of the docstring combined); the rank-one terms of
    # all branches are stacked and contracted by batched matmuls.
    left1 = (np.swapaxes(c, -1, -2) @ Mdiag).reshape(lead + (nb * 3, 9))
    right1 = Mdiag.reshape(lead + (nb * 3, 9))
    left2 = (theta[..., None] * (Mab + Mba)).reshape(lead + (nb * 3, 9))
    right2 = (xb[..., None] * Mab + xa[..., None] * Mba).reshape(lead + (nb * 3, 9))
    A = np.swapaxes(left1, -1, -2) @ right1 + np.swapaxes(left2, -1, -2) @ right2
    A = A.reshape(lead + (3, 3, 3, 3))
    if volumetric:
        A = A + (mat.kappa * J * J)[..., None, None, None, None] * np.einsum(
            "...ji,...lk->...ijkl", Finv, Finv
        )
    A = A - np.einsum("...il,...jk->...ijkl", P, Finv)
    return A
