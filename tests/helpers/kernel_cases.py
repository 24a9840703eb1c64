"""Material kernel cases that the kernel tests share: a material of N branches, random
point-first states, and one call of a compiled point loop with its output arrays."""

from __future__ import annotations

import numpy as np

from smpvisco.mechanics.material import ViscoelasticMaterial, evaluate, initial_state
from smpvisco.mechanics.material_reference import EQUAL_EIG_RTOL, MAX_ITER, MAX_STEP, STEP_TOL

N = 12
RNG = np.random.default_rng(17)
MAT = ViscoelasticMaterial(
    G_eq=0.07, kappa=800.0, G=RNG.uniform(0.5, 40.0, N), tau=10.0 ** np.linspace(5, -15, N)
)


def random_case(n, seed):
    """Point-first F, a viscous state from two reference steps, and per-point time steps."""
    rng = np.random.default_rng(seed)

    def deformation(size):
        F = np.eye(3) + size * rng.standard_normal((n, 3, 3))
        F[np.linalg.det(F) < 0.3] = np.eye(3)
        return F

    state = initial_state(MAT, (n,))
    for dt, size in ((0.3, 0.2), (50.0, 0.3)):
        F = np.moveaxis(deformation(size), 0, -1)
        state = evaluate(MAT, F, state, dt, backend="numpy").state
    state = np.ascontiguousarray(np.moveaxis(state, -1, 0))  # (n, N, 3, 3)
    dt = 10.0 ** rng.uniform(-20, 20, n)
    dt[: n // 8] = 0.0
    dt[n // 8 : n // 4] = np.inf
    return deformation(0.35), state, dt


def run(routine, F, state, dt, *, limits=(0.0, np.inf), flags=(True, True, True), tol=None, **kw):
    """``routine``'s status and outputs on the case (``tol``: the local Newton's step
    tolerance, step cap and iteration cap; ``kw`` passed to ``routine``)."""
    n = F.shape[0]
    outputs = tuple(
        np.full(shape, np.nan)
        for shape in ((n, 3, 3), (n, 3, 3, 3, 3), (n, 3, 3), (n, N, 3, 3), (n, N, 3, 3), (n,))
    )
    params = (
        MAT._moduli,
        MAT.tau,
        MAT.kappa,
        tol or (STEP_TOL, MAX_STEP, MAX_ITER),
        (EQUAL_EIG_RTOL, float(limits[0]), float(limits[1])),
    )
    status = routine((F, state, dt), params, flags, outputs, **kw)
    return status, outputs
