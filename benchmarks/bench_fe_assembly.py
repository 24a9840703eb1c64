"""Benchmark: the hand-written membrane assembly against scikit-fem ``asm`` of the same form.

One residual + tangent evaluation of the Q1/P0 mean-dilatation weak form on the membrane
unit cell (default mesh of config.yaml, 512 hexahedra), at a compressed, viscoelastic state,
by two routes that give the same matrix (tests/test_fe_skfem.py checks that to round-off):

- hand-written: ``Problem.evaluate`` (``fe.assembly.element_response`` kernels, scatter
  straight into the reduced periodic numbering with a precomputed CSC pattern);
- scikit-fem: ``basis.interpolate`` for grad u, ``asm`` of a ``LinearForm`` (residual) and
  a ``BilinearForm`` (material tangent), the mean-dilatation term as a mixed Q1-P0
  ``BilinearForm`` B with static condensation B diag(p'/V) B^T, then the periodic
  reduction T^T f, T^T K T with a sparse elimination matrix T.

Both call the same material routine once; its time is reported apart. Then the linear
solve: ``skfem.solve`` (scipy ``spsolve``) against the project's SuperLU factorisation
(MMD on K + K^T, symmetric mode), which also yields the inertia count. CPU seconds
(``time.process_time``), best of ``--repeats``, ratios in the same run.

    .venv/bin/python benchmarks/bench_fe_assembly.py [--mesh mesh] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import yaml
from skfem import (
    Basis,
    BilinearForm,
    ElementHex0,
    ElementHex1,
    ElementVector,
    LinearForm,
    asm,
    solve,
)

from smpvisco.fe.assembly import deformation_gradient
from smpvisco.fe.driver import build_membrane
from smpvisco.fe.newton import Factorization, newton
from smpvisco.synthetic import truth_file, truth_response

ROOT = Path(__file__).resolve().parents[1]


def best_cpu(fn, repeats):
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def elimination_matrix(problem) -> sp.csr_matrix:
    """Sparse T with u (node-major) = T a + u_0, from the DofMap."""
    dm, X = problem.dofmap, problem.disc.points
    node, comp = np.nonzero(dm.free_index >= 0)
    rows, cols = [3 * node + comp], [dm.free_index[node, comp]]
    data = [np.ones(node.size)]
    for m, M in enumerate(dm.macro):
        field = (X @ M.T).ravel()
        nz = np.nonzero(field)[0]
        rows.append(nz)
        cols.append(np.full(nz.size, dm.n_nodal + m))
        data.append(field[nz])
    return sp.csr_matrix(
        (np.concatenate(data), (np.concatenate(rows), np.concatenate(cols))),
        shape=(X.size, problem.n),
    )


@LinearForm
def _internal(v, w):
    return np.einsum("iJ...,iJ...->...", w["P"], v.grad)


@BilinearForm
def _material(du, v, w):
    return np.einsum("iJ...,iJkL...,kL...->...", v.grad, w["A"], du.grad)


@BilinearForm
def _dilatation(q, v, w):
    return q * np.einsum("iJ...,iJ...->...", w["cof"], v.grad)


def skfem_route(problem, bases, T, order, u_nodal, state, dt):
    """Residual and tangent in reduced DOFs by scikit-fem."""
    basis, basis_p = bases
    c = problem.constitutive
    u = np.zeros(basis.N)
    u[order] = u_nodal.ravel()
    F = np.eye(3)[:, :, None, None] + basis.interpolate(u).grad
    Fm = np.moveaxis(F, (0, 1), (-2, -1))
    J = np.linalg.det(Fm)
    FiT = np.moveaxis(np.linalg.inv(Fm), (-2, -1), (1, 0))
    cof = J * FiT
    volume = basis.dx.sum(axis=1)
    theta = (J * basis.dx).sum(axis=1) / volume
    p = c.pressure(theta)[:, None]
    P_iso, A_iso, _ = c.isochoric(F, state, dt, True)
    A = A_iso + p * J * (
        np.einsum("iJ...,kL...->iJkL...", FiT, FiT) - np.einsum("iL...,kJ...->iJkL...", FiT, FiT)
    )
    f = asm(_internal, basis, P=P_iso + p * cof)
    B = asm(_dilatation, basis_p, basis, cof=cof)  # (n_u, n_el), columns g_e
    K = asm(_material, basis, A=A)
    K = K + B @ sp.diags(c.dpressure(theta) / volume) @ B.T
    Tp = _permuted(T, order)
    return Tp.T @ f, (Tp.T @ K @ Tp).tocsc()


def _permuted(T, order):
    """T in scikit-fem's DOF numbering: row order[k] of the result is row k of T."""
    perm = np.empty_like(order)
    perm[order] = np.arange(order.size)
    return T[perm]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="mesh")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--terms", type=int, default=27)
    args = parser.parse_args(argv)
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    card = truth_response.dense_prony(
        truth_file.load_truth(ROOT / "data/reference/virtual_nafion.yaml"), args.terms
    )
    card["G_eq"], card["kappa"] = config["paper"]["G_eq"], config["paper"]["kappa"]
    problem, _, _, _ = build_membrane(config["membrane"], card, args.mesh)
    # an equilibrium state: the cell compressed by 1 % in one viscous step (dt_r = 1 s)
    dt = 1.0
    pv = problem.prescribed_values(-0.01 * problem.cell.geometry.thickness)
    state0 = problem.constitutive.initial_state((problem.disc.n_elements, problem.disc.n_quad))
    res = newton(problem, np.zeros(problem.n), pv, state0, dt)
    a, state = res.a, state0

    t_hand, ev = best_cpu(lambda: problem.evaluate(a, pv, state, dt), args.repeats)
    F = np.moveaxis(deformation_gradient(problem.disc, *problem.fields(a, pv)), (2, 3), (0, 1))
    t_material, _ = best_cpu(
        lambda: problem.constitutive.isochoric(F, state, dt, True), args.repeats
    )

    basis = Basis(problem.cell.mesh, ElementVector(ElementHex1()), intorder=3)
    bases = (basis, basis.with_element(ElementHex0()))
    order = basis.nodal_dofs.T.ravel()
    t_setup, T = best_cpu(lambda: elimination_matrix(problem), 1)
    u = problem.displacement(a, pv)
    t_sk, (r_sk, K_sk) = best_cpu(
        lambda: skfem_route(problem, bases, T, order, u, state, dt), args.repeats
    )
    rel_r = np.abs(r_sk - ev.r).max() / ev.force_scale  # r ~ 0 at equilibrium
    rel_K = abs(K_sk - ev.K).max() / abs(ev.K).max()

    t_spsolve, _ = best_cpu(lambda: solve(ev.K, -ev.r), args.repeats)
    t_splu, lu = best_cpu(lambda: Factorization(ev.K, "MMD_AT_PLUS_A", True), args.repeats)
    t_back, _ = best_cpu(lambda: lu.solve(-ev.r), args.repeats)

    h, s = t_hand - t_material, t_sk - t_material
    print(f"mesh {args.mesh}: {problem.cell.n_elements} hexahedra, {problem.n} reduced DOFs")
    print(f"agreement: max |dr| / force scale {rel_r:.1e}, max |dK| / max |K| {rel_K:.1e}")
    print(f"residual + tangent, CPU s (best of {args.repeats}):")
    print(f"  material point (both routes)  {t_material:.4f}")
    print(f"  hand-written  total {t_hand:.4f}  without material {h:.4f}")
    print(f"  scikit-fem    total {t_sk:.4f}  without material {s:.4f}")
    print(f"  ratio scikit-fem / hand-written: total {t_sk / t_hand:.2f}, kernels {s / h:.2f}")
    print(f"  (scikit-fem route: sparse elimination matrix built once in {t_setup:.4f} s)")
    print("linear solve, CPU s:")
    print(f"  skfem.solve (spsolve)            {t_spsolve:.4f}")
    print(
        f"  SuperLU MMD sym factor + solve   {t_splu + t_back:.4f}  "
        f"(ratio {t_spsolve / (t_splu + t_back):.2f}; inertia: {lu.negative_pivots} negative)"
    )


if __name__ == "__main__":
    main()
