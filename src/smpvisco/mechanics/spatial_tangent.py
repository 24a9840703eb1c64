"""Compiled (numba) consistent tangent of the material kernel, in spatial form.

The tangent is accumulated in spatial form, a_imkn with A_iJkL = a_imkn F^-1_Jm F^-1_Ln,
over the branches (symmetric in (i, m): 6 x 9 entries per branch), and pulled back once per
point.

Spatial tangent of an elastic sum B = sum_i G_i b_bar_i (derived from b = F C_v^-1 F^T,
b_bar = b / det(b)^(1/3), tau = dev(B)):

    a_imkn = d_ik B_mn + d_mk B_ni - 2/3 (B_im d_kn + d_im B_nk) + 2/9 tr(B) d_im d_kn.

Spectral branches contribute sum_ab c_ab N_aa (x) N_bb + sum_(a<b) theta_ab
(N_ab + N_ba) (x) (x_b N_ab + x_a N_ba) with N_ab = n_a (x) n_b (the module docstring of
``material_reference`` with F^-1 pulled out), and the volumetric part and the geometric
term add kappa J^2 d_im d_kn - tau_in d_mk.
"""

from __future__ import annotations

import numpy as np

from smpvisco.mechanics.branch_update import Q_DEV
from smpvisco.mechanics.jit import inline_jit
from smpvisco.mechanics.tensor3 import PAIRS

# (i, m) index pairs of the symmetric first slot of the spatial tangent.
SYM_I = np.array([0, 1, 2, 0, 0, 1])
SYM_M = np.array([0, 1, 2, 1, 2, 2])


@inline_jit
def spectral_tangent(x, n, spec, coef, a6, scratch):
    """Add one spectral branch's spatial tangent to a6 (6 x 9).

    spec = (em = expm1(2e), tau_p, inverse Jacobian); coef = (G, w, equal-eigenvalue
    tolerance); scratch = the branch scratch with the rank-one factors (left 6 x 6, right
    6 x 9) last. c_ab = dtau_a/deps_tr,b and theta_ab as in the module docstring of
    material_reference.
    The branch's tangent is six rank-one terms left_r (x) right_r: r = a < 3 the diagonal
    terms N_aa (x) sum_b c_ab N_bb, r = 3 + (a, b) the pair terms; they are built first
    and added to a6 in one pass (one load and store of a6 per entry instead of six).
    """
    em, tau_p, inv = spec
    G, w, eq_rtol = coef
    mq, c = scratch[4], scratch[5]
    left, right = scratch[9], scratch[10]
    for a in range(3):
        for b in range(3):
            mq[a, b] = Q_DEV[a, 0] * (inv[0, 0] * Q_DEV[b, 0] + inv[0, 1] * Q_DEV[b, 1]) + Q_DEV[
                a, 1
            ] * (inv[1, 0] * Q_DEV[b, 0] + inv[1, 1] * Q_DEV[b, 1])
    for b in range(3):
        zm = ((1.0 + em[0]) * mq[0, b] + (1.0 + em[1]) * mq[1, b] + (1.0 + em[2]) * mq[2, b]) / 3.0
        for a in range(3):
            c[a, b] = 2.0 * G * w * ((1.0 + em[a]) * mq[a, b] - zm)
    nn = scratch[8]
    for b in range(3):  # nn[b] = n_b (x) n_b as a 9-vector
        for kk in range(3):
            for m in range(3):
                nn[b, 3 * kk + m] = n[kk, b] * n[m, b]
    for a in range(3):  # diagonal terms: N_aa[im] (sum_b c_ab N_bb[kn])
        for s in range(6):
            left[a, s] = nn[a, 3 * SYM_I[s] + SYM_M[s]]
        for t in range(9):
            right[a, t] = c[a, 0] * nn[0, t] + c[a, 1] * nn[1, t] + c[a, 2] * nn[2, t]
    for pq in range(3):
        a = PAIRS[pq, 0]
        b = PAIRS[pq, 1]
        xa = x[a]
        xb = x[b]
        gap = xa - xb
        if abs(gap) <= eq_rtol * max(xa, xb):
            theta = 0.5 * (
                c[a, a] / (2.0 * xa)
                + c[b, b] / (2.0 * xb)
                - c[a, b] / (2.0 * xb)
                - c[b, a] / (2.0 * xa)
            )
        else:
            theta = (tau_p[a] - tau_p[b]) / gap
        r = 3 + pq
        for s in range(6):
            i = SYM_I[s]
            m = SYM_M[s]
            left[r, s] = theta * (n[i, a] * n[m, b] + n[i, b] * n[m, a])
        for kk in range(3):
            for m in range(3):
                right[r, 3 * kk + m] = xb * n[kk, a] * n[m, b] + xa * n[kk, b] * n[m, a]
    for s in range(6):
        l0, l1, l2 = left[0, s], left[1, s], left[2, s]
        l3, l4, l5 = left[3, s], left[4, s], left[5, s]
        for t in range(9):
            a6[s, t] += (
                l0 * right[0, t]
                + l1 * right[1, t]
                + l2 * right[2, t]
                + l3 * right[3, t]
                + l4 * right[4, t]
                + l5 * right[5, t]
            )


@inline_jit
def pull_back(a6, bsum, tau, Finv, kappa_J2, out):
    """A_iJkL = a_imkn F^-1_Jm F^-1_Ln with the elastic sum, volumetric and geometric terms.

    out = (A of the point, two 3 x 3 x 3 x 3 scratch arrays).
    """
    A, full, half = out
    for s in range(6):
        i = SYM_I[s]
        m = SYM_M[s]
        for kk in range(3):
            for nn in range(3):
                full[i, m, kk, nn] = a6[s, 3 * kk + nn]
                full[m, i, kk, nn] = a6[s, 3 * kk + nn]
    trb = bsum[0, 0] + bsum[1, 1] + bsum[2, 2]
    for i in range(3):
        for m in range(3):
            dim = 1.0 if i == m else 0.0
            for kk in range(3):
                for nn in range(3):
                    dkn = 1.0 if kk == nn else 0.0
                    v = full[i, m, kk, nn]
                    if i == kk:
                        v += bsum[m, nn]
                    if m == kk:
                        v += bsum[nn, i] - tau[i, nn]
                    v -= 2.0 / 3.0 * (bsum[i, m] * dkn + dim * bsum[nn, kk])
                    v += (2.0 / 9.0 * trb + kappa_J2) * dim * dkn
                    full[i, m, kk, nn] = v
    half[:, :, :, :] = 0.0  # half[i, J, k, n] = sum_m full[i, m, k, n] F^-1_Jm
    for i in range(3):
        for jj in range(3):
            for m in range(3):
                f = Finv[jj, m]
                for kk in range(3):
                    for nn in range(3):
                        half[i, jj, kk, nn] += full[i, m, kk, nn] * f
    for i in range(3):
        for jj in range(3):
            for kk in range(3):
                for ll in range(3):
                    A[i, jj, kk, ll] = (
                        half[i, jj, kk, 0] * Finv[ll, 0]
                        + half[i, jj, kk, 1] * Finv[ll, 1]
                        + half[i, jj, kk, 2] * Finv[ll, 2]
                    )
