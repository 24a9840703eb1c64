"""Compile (or load from numba's on-disk cache) every kernel signature the package uses.

``python -m smpvisco.fe.warm`` runs the material kernel's serial and parallel routes and
the FE assembly kernel once on tiny inputs of the types the package passes them (the
material's read-only moduli, contiguous float arrays, int64 connectivity and DOF maps, an
int32 scatter map), so that processes started afterwards (``make test``'s pytest-xdist
workers, Snakemake's jobs) load the cache instead of each compiling the same kernels at
the same time. Prints the seconds each took; a second run only loads.
"""

from __future__ import annotations

import time

import numpy as np

from smpvisco.fe import assembly_kernel
from smpvisco.fe.assembly import discretise
from smpvisco.fe.mesh import build_block_cell
from smpvisco.mechanics import kernel
from smpvisco.mechanics.material import ViscoelasticMaterial, kernel_params


def _material_call(n_points: int = 2):
    """(inputs, params, flags, outputs) of the kernel as ``material.evaluate_point_first``
    builds them, for a two-branch material."""
    mat = ViscoelasticMaterial(G_eq=1.0, kappa=10.0, G=np.array([1.0, 2.0]), tau=[1.0, 10.0])
    N = mat.n_branches
    F = np.tile(np.eye(3), (n_points, 1, 1))
    F[:, 0, 1] = 0.1
    inputs = (F, np.tile(np.eye(3), (n_points, N, 1, 1)), np.ones(n_points))
    params = kernel_params(mat)
    outputs = (
        np.empty((n_points, 3, 3)),
        np.empty((n_points, 3, 3, 3, 3)),
        np.empty((n_points, 3, 3)),
        np.empty((n_points, N, 3, 3)),
        np.empty((n_points, N, 3, 3)),
        np.empty(n_points),
    )
    return inputs, params, (True, True, True), outputs


def warm_material() -> tuple[float, float]:
    """Seconds of the serial and of the parallel route (each compiled or loaded)."""
    t0 = time.perf_counter()
    kernel.evaluate_points(*_material_call())
    t1 = time.perf_counter()
    # Called directly (not through evaluate_points_threaded): compiled even where numba
    # has one thread only, as a machine with more may later run it from the same cache.
    kernel.evaluate_points_parallel(*_material_call(), 2)
    return t1 - t0, time.perf_counter() - t1


def warm_assembly() -> float:
    """Seconds of the FE kernels (``kinematics``, ``assemble``) on a one-element mesh."""
    t0 = time.perf_counter()
    disc = discretise(build_block_cell(n=1))
    n_el, n_q = disc.dx.shape
    F, J = np.empty((n_el, n_q, 3, 3)), np.empty((n_el, n_q))
    w = np.zeros((disc.points.shape[0], 3))
    assembly_kernel.kinematics(disc.conn, disc.grads, w, np.zeros((3, 3)), (F, J))
    n_loc = 24 + 1
    inputs = (F, np.zeros((n_el, n_q, 3, 3)), np.zeros((n_el, n_q, 3, 3, 3, 3)), disc.dx)
    inputs += (np.zeros(n_el),)
    element = (disc.grads, np.zeros((1, 3, 3)), np.zeros(n_el), disc.volume)
    dof = np.arange(n_el * n_loc, dtype=np.int64).reshape(n_el, n_loc)
    slot = np.full((n_el, n_loc, n_loc), -1, dtype=np.int32)
    outputs = (np.empty(dof.size), np.empty(dof.size), np.empty(0))
    assembly_kernel.assemble(inputs, element, (dof, slot), True, outputs)
    return time.perf_counter() - t0


def main() -> None:
    serial, parallel = warm_material()
    assembly = warm_assembly()
    print(
        f"numba kernels compiled or loaded: material {serial:.1f} s serial, "
        f"{parallel:.1f} s parallel; FE assembly {assembly:.1f} s"
    )


if __name__ == "__main__":
    main()
