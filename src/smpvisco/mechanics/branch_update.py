"""Compiled (numba) update of the Maxwell branches at one point: the return map.

The same integrator as the NumPy reference route (:mod:`smpvisco.mechanics.material_reference`):
the trial tensor b_e^tr = F C_v^-1 F^T of each active branch is diagonalised
(``tensor3.jacobi_lanes``), its trial strains taken (:func:`trial_strains`), and the local
Newton of the exponential-map return map runs in the 2-D deviatoric plane for each branch
until *its* update is below the step tolerance (the vectorised route iterates every point
of a chunk until the slowest one has converged); the branches of a point iterate in
lockstep (:func:`return_map_lanes`). Then each branch's stress and new state
(:func:`branch_result`), and the two limits the point loop takes without the return map:
a fully relaxed branch's state, and the principal stresses added back in the lab frame.
The status codes are the kernel's (turned into the reference route's exceptions by
``material``).

The kernel runs these steps on groups of points in packed arithmetic
(:mod:`smpvisco.mechanics.lanes`, operation for operation the same); the one-branch forms
here are its specification and, through the one-point loop of
``tests/helpers/pointwise_kernel.py``, the route it is tested against bitwise. Both take
exp, expm1 and log from :mod:`smpvisco.mechanics.lane_math` (the kernel needs them packed;
within 2 ulp of numpy's, which the NumPy reference route keeps)."""

from __future__ import annotations

import numpy as np

from smpvisco.mechanics import lane_math
from smpvisco.mechanics.jit import inline_jit

_S2 = 1.0 / np.sqrt(2.0)
_S6 = 1.0 / np.sqrt(6.0)
# Orthonormal basis of the deviatoric plane (the same as material_reference's).
Q_DEV = np.array([[_S2, _S6], [-_S2, _S6], [0.0, -2.0 * _S6]])

# Status codes of the kernel (turned into the reference's exceptions by the caller).
OK = 0
NON_POSITIVE_J = 1
NOT_POSITIVE_DEFINITE = 2
NOT_CONVERGED = 3


@inline_jit
def _weights(k):
    """w = 1/(1+k), kw = k/(1+k), exact in both limits (as material_reference's)."""
    if k == np.inf:
        return 0.0, 1.0
    w = 1.0 / (1.0 + k)
    kw = k * w if k < 1.0 else 1.0 / (1.0 + 1.0 / k)
    return w, kw


@inline_jit
def _jac_inv(z, w, kw, inv):
    """Inverse of w I + 2 kw Q^T diag(z) Q into inv (2 x 2)."""
    s00 = (
        z[0] * Q_DEV[0, 0] * Q_DEV[0, 0]
        + z[1] * Q_DEV[1, 0] * Q_DEV[1, 0]
        + z[2] * Q_DEV[2, 0] * Q_DEV[2, 0]
    )
    s01 = (
        z[0] * Q_DEV[0, 0] * Q_DEV[0, 1]
        + z[1] * Q_DEV[1, 0] * Q_DEV[1, 1]
        + z[2] * Q_DEV[2, 0] * Q_DEV[2, 1]
    )
    s11 = (
        z[0] * Q_DEV[0, 1] * Q_DEV[0, 1]
        + z[1] * Q_DEV[1, 1] * Q_DEV[1, 1]
        + z[2] * Q_DEV[2, 1] * Q_DEV[2, 1]
    )
    a = w + 2.0 * kw * s00
    b = 2.0 * kw * s01
    d = w + 2.0 * kw * s11
    det = a * d - b * b
    inv[0, 0] = d / det
    inv[0, 1] = -b / det
    inv[1, 0] = -b / det
    inv[1, 1] = a / det


@inline_jit
def _newton_iteration(e_tr, wk, d, row, tol):
    """One local-Newton iteration of one branch (a row of the lanes of
    :func:`return_map_lanes`): e from d, residual, update of d; on convergence the last
    update carried into exp(2e) to first order. Returns (converged, update size)."""
    step_tol, max_step = tol[0], tol[1]
    w, kw = wk[0], wk[1]
    e, em, z, inv, dq = row
    d0, d1 = d[0], d[1]
    for a in range(3):
        e[a] = d0 * Q_DEV[a, 0] + d1 * Q_DEV[a, 1]
        em[a] = lane_math.expm1(2.0 * e[a])
        z[a] = 1.0 + em[a]
    mean = (em[0] + em[1] + em[2]) / 3.0
    r0 = 0.0
    r1 = 0.0
    for a in range(3):
        ra = w * (e[a] - e_tr[a]) + kw * (em[a] - mean)
        r0 += ra * Q_DEV[a, 0]
        r1 += ra * Q_DEV[a, 1]
    _jac_inv(z, w, kw, inv)
    delta0 = -(inv[0, 0] * r0 + inv[0, 1] * r1)
    delta1 = -(inv[1, 0] * r0 + inv[1, 1] * r1)
    biggest = max(abs(delta0), abs(delta1))
    if biggest > max_step:
        delta0 *= max_step / biggest
        delta1 *= max_step / biggest
    d[0] = d0 + delta0
    d[1] = d1 + delta1
    if biggest > step_tol:
        return False, biggest
    for a in range(3):
        dq[a] = delta0 * Q_DEV[a, 0] + delta1 * Q_DEV[a, 1]
        e[a] = d[0] * Q_DEV[a, 0] + d[1] * Q_DEV[a, 1]
        em[a] += 2.0 * z[a] * dq[a]
        z[a] = 1.0 + em[a]
    _jac_inv(z, w, kw, inv)
    return True, biggest


@inline_jit
def return_map_lanes(e_tr, k, tol, lanes, count):
    """Solve w (e - e_tr) + kw dev(exp(2e)) = 0 (material_reference.return_map) for the
    branches (lanes) j < count whose status[j] is OK, in lockstep: one Newton iteration of
    every unconverged branch in turn (their chains of exponentials and divisions overlap),
    each branch iterating until *its* update is below the step tolerance.

    e_tr (N, 3) deviatoric trial strains, k (N,); tol = (step tolerance, step limit,
    iteration limit); lanes = (e, em = expm1(2e), z, inv (N, 2, 2) the inverse Jacobian at
    the solution, dq, d (N, 2) the unknowns in the deviatoric plane, wk (N, 2) = (w, kw),
    last (N,) the last update size, status (N,)). A branch that does not converge in the
    iteration limit gets status NOT_CONVERGED. The last update (<= step tolerance) is
    carried into exp(2e) to first order, exact to round-off (the neglected term is
    ~ tolerance^2).
    """
    e, em, z, inv, dq, d, wk, last, status = lanes
    left = 0
    for j in range(count):
        if status[j] != OK:
            continue
        w, kw = _weights(k[j])
        wk[j, 0], wk[j, 1] = w, kw
        d0 = e_tr[j, 0] * Q_DEV[0, 0] + e_tr[j, 1] * Q_DEV[1, 0] + e_tr[j, 2] * Q_DEV[2, 0]
        d1 = e_tr[j, 0] * Q_DEV[0, 1] + e_tr[j, 1] * Q_DEV[1, 1] + e_tr[j, 2] * Q_DEV[2, 1]
        den = 1.0 + 2.0 * k[j]
        d0 = d0 / den
        d1 = d1 / den
        if not np.isfinite(d0) or not np.isfinite(d1):
            d0 = 0.0
            d1 = 0.0
        d[j, 0], d[j, 1] = d0, d1
        last[j] = np.inf
        status[j] = NOT_CONVERGED  # until its update is small enough
        left += 1
    for _ in range(tol[2]):
        if left == 0:
            break
        for j in range(count):
            if status[j] != NOT_CONVERGED:
                continue
            row = (e[j], em[j], z[j], inv[j], dq[j])
            converged, last[j] = _newton_iteration(e_tr[j], wk[j], d[j], row, tol)
            if converged:
                status[j] = OK
                left -= 1


@inline_jit
def trial_strains(x, e_tr):
    """Deviatoric trial log strains e_tr = dev(log(x) / 2) of the trial eigenvalues x;
    returns (status, mean log strain): NOT_POSITIVE_DEFINITE unless all x > 0."""
    if not (x[0] > 0.0 and x[1] > 0.0 and x[2] > 0.0):
        return NOT_POSITIVE_DEFINITE, 0.0
    for a in range(3):
        e_tr[a] = 0.5 * lane_math.log(x[a])
    mean = (e_tr[0] + e_tr[1] + e_tr[2]) / 3.0
    for a in range(3):
        e_tr[a] -= mean
    return OK, mean


@inline_jit
def branch_result(eig, em, G, Finv, out, fa):
    """Principal Kirchhoff stresses tau_p = G dev(exp(2e) - 1) and the new state
    C_v^-1 = F^-1 (sum_a exp(2 eps_a) n_a n_a^T) F^-T, exp(2 eps_a) = exp(2e_a) exp(2 mean),
    of one branch after its return map; eig = (x, n, mean log strain), out = (tau_p, new
    state), fa: 3 x 3 scratch."""
    n, mean = eig[1], eig[2]
    tau_p, f = out
    emean = (em[0] + em[1] + em[2]) / 3.0
    for a in range(3):
        tau_p[a] = em[a] - emean
    vol = lane_math.exp(2.0 * mean)
    for a in range(3):
        for r in range(3):
            fa[r, a] = Finv[r, 0] * n[0, a] + Finv[r, 1] * n[1, a] + Finv[r, 2] * n[2, a]
    for r in range(3):
        for s in range(r, 3):
            v = 0.0
            for a in range(3):
                v += (1.0 + em[a]) * vol * fa[r, a] * fa[s, a]
            f[r, s] = v
            f[s, r] = v
    for a in range(3):
        tau_p[a] *= G


@inline_jit
def add_principal(n, tau_p, tau, branch_row, branch_stress):
    """tau += sum_a tau_p,a n_a n_a^T (and, if asked for, the branch's own stress into
    tau_br[p, i], branch_row = (tau_br, p, i))."""
    tau_br, p, i = branch_row
    for r in range(3):
        for s in range(3):
            v = n[r, 0] * tau_p[0] * n[s, 0]
            v += n[r, 1] * tau_p[1] * n[s, 1]
            v += n[r, 2] * tau_p[2] * n[s, 2]
            tau[r, s] += v
            if branch_stress:
                tau_br[p, i, r, s] = v


@inline_jit
def relaxed_state(Finv, iso, out):
    """C_v^-1 of a fully relaxed branch: J^(2/3) C^-1 = F^-1 F^-T / iso."""
    for r in range(3):
        for s in range(3):
            c_rs = Finv[r, 0] * Finv[s, 0] + Finv[r, 1] * Finv[s, 1] + Finv[r, 2] * Finv[s, 2]
            out[r, s] = c_rs / iso
