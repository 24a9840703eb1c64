"""Global refinement of the time-domain shift factors: all overlapping pairs at once.

All pairs (i < j, not only neighbours) that overlap by >= ``min_points`` on each side are
solved at once, W^T r(A) = 0 over all log10 aT with the reference segment fixed (Newton
from the chain, overlap sets updated until stable); with many segments this reduces the
error accumulation of the chain. The covariance is the sandwich of
:mod:`smpvisco.identification.shift.time_domain` ("Uncertainty") over all pairs.

The Newton iteration uses the smoothed Jacobian W, so it converges linearly (the largest
step shrinks about twentyfold per iteration on the shipped data). Along a direction the
overlaps hardly fix (a segment on a plateau, a flat overlap) it can instead cycle or
creep at the step limit: the virtual kinked specimen's 130 degC segment cycled between
two states 0.05 decades apart for hundreds of iterations (five of the 100-iteration passes,
four seconds a shift). When the largest step has not halved over two iterations
(``STALL_RATIO``, after ``STALL_AFTER``), the iteration stops and ``stalled`` is recorded; the
segment is then within that step of the fixed point, far inside the profile std of its
flat pair (:mod:`smpvisco.identification.shift.pair_profile`).
"""

from __future__ import annotations

import numpy as np

from smpvisco.identification.shift.curves import overlap_masks, pair_eval

# A Newton pass stops when its largest step is above this fraction of the step two
# iterations before (cycling or creeping), after this many iterations.
STALL_RATIO = 0.5
STALL_AFTER = 5


def sigma_vector(curves) -> np.ndarray:
    """The noise of every point of the stacked data vector."""
    return np.concatenate([np.full(c.x.size, c.sigma) for c in curves])


def refine_all_pairs(curves, A0, ref, min_points, step):
    """All overlapping pairs at once from the chain's A0 (module docstring); returns (A, cov,
    diagnostics)."""
    n = len(curves)
    free = np.array([k for k in range(n) if k != ref])
    n_data = sum(c.x.size for c in curves)

    def pair_set(A):
        out = []
        for i in range(n):
            for j in range(i + 1, n):
                masks = overlap_masks(curves[i], curves[j], A[i] - A[j])
                if min(np.count_nonzero(masks[0]), np.count_nonzero(masks[1])) >= min_points:
                    out.append((i, j, masks))
        return out

    def normal_equations(A, pairs, data_jacobian=False):
        """K = W^T J, F = W^T r over the free parameters (and B = W^T dr/dy)."""
        K = np.zeros((free.size, free.size))
        F = np.zeros(free.size)
        B = np.zeros((free.size, n_data)) if data_jacobian else None
        chi2, n_res = 0.0, 0
        for i, j, masks in pairs:
            ci, cj = curves[i], curves[j]
            r, jac, smooth, dy, _ = pair_eval(ci, cj, A[i] - A[j], masks, data_jacobian)
            # d = A_i - A_j: d r / d A_i = jac, d r / d A_j = -jac (same for the weights).
            J = np.zeros((r.size, n))
            Wt = np.zeros((r.size, n))
            J[:, i], J[:, j], Wt[:, i], Wt[:, j] = jac, -jac, smooth, -smooth
            J, Wt = J[:, free], Wt[:, free]
            K += Wt.T @ J
            F += Wt.T @ r
            if data_jacobian:
                cols = np.r_[ci.offset : ci.offset + ci.x.size, cj.offset : cj.offset + cj.x.size]
                B[:, cols] += Wt.T @ dy
            chi2 += float(r @ r)
            n_res += r.size
        return K, F, B, chi2, n_res

    A = A0.copy()
    pairs = pair_set(A)
    iterations, stalled = 0, False
    for _ in range(5):
        steps = []
        for _ in range(100):
            K, F, _, _, _ = normal_equations(A, pairs)
            delta = np.clip(-np.linalg.lstsq(K, F, rcond=None)[0], -step, step)
            A[free] += delta
            iterations += 1
            steps.append(float(np.max(np.abs(delta))))
            if steps[-1] < 1e-13:
                break
            if len(steps) > STALL_AFTER and steps[-1] > STALL_RATIO * steps[-3]:
                stalled = True  # module docstring: a direction the overlaps hardly fix
                break
        new = pair_set(A)
        same = len(new) == len(pairs) and all(
            a[:2] == b[:2] and np.array_equal(a[2][0], b[2][0]) and np.array_equal(a[2][1], b[2][1])
            for a, b in zip(new, pairs, strict=True)
        )
        pairs = new
        if same or stalled:
            break

    K, F, B, chi2, n_res = normal_equations(A, pairs, data_jacobian=True)
    chi2_red = chi2 / max(n_res - free.size, 1)
    Kinv = np.linalg.pinv(K)
    G = -Kinv @ B  # d(free log10 aT) / d(points)
    cov = np.zeros((n, n))
    cov[np.ix_(free, free)] = (G * sigma_vector(curves) ** 2) @ G.T * chi2_red
    info = {
        "n_pairs": len(pairs),
        "n_residuals": n_res,
        "chi2_reduced": chi2_red,
        "iterations": iterations,
        "max_abs_last_step": float(np.max(np.abs(delta))),
        "stalled": stalled,
    }
    return A, cov, info
