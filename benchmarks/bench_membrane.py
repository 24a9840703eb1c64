"""Benchmark of the FE membrane: cost per Newton iteration beside FElupe, and whole protocols.

Default (``make bench-membrane``): on each mesh (``--meshes``, default the 512- and
2,048-hexahedra cells) and for N = 0 and N = 27 Maxwell branches, one Newton iteration of
ours (material update + tangent, assembly, factorisation and solve of the reduced periodic
system) and of FElupe's Q1/P0 nearly incompressible neo-Hooke body on the same mesh and the
same deformed state (``SolidBodyNearlyIncompressible``; FElupe has no periodic constraints:
thickness fixed at the bottom and prescribed at the top, in-plane rigid motions removed at
two bottom nodes, every other DOF free, as many unknowns as ours within 3 %; vector + matrix
assembly, partition, solve). CPU time of one thread (``threads=1``). Two anchor rows per
case: FElupe with its default linear solver (scipy's ``spsolve``: SuperLU, COLAMD, partial
pivoting) and FElupe at its best, given the linear solver and ordering ours uses
(``fe.newton.Factorization``: SuperLU, MMD_AT_PLUS_A, symmetric mode); where pypardiso is
installed (requirements-pardiso.txt) a third row puts PARDISO on both sides. Each ratio
ours / FElupe comes from ``--repeats`` (at least 5) pairs timed alternately (ABAB...: a
change of the machine's load between two blocks of timings cannot bias it): the median of
the pair ratios and its median absolute deviation. Ours is split into the material update
(at N = 27 also per branch and integration point), the compiled assembly (beside it, in
brackets, the same evaluation by the NumPy reference route, ``Problem.assembly =
"numpy"``: the "before") and SuperLU's factorisation + solve (and PARDISO's, analysis
reused, as in a Newton loop); the split is medians of ``--repeats``. The kernels'
first-call cost (numba compile in a fresh checkout, else the load of the on-disk cache) is
printed first and never timed in the table.
The deformed state is a 2 % thickness compression at T_ref with a reduced-time increment
of ``--dt`` s (the compression increments of the protocol), where about half of the 27
branches are neither frozen nor relaxed. FElupe is a benchmark-only requirement
(requirements-bench.txt); without it only our figures are printed.

``--viscous-felupe``: the same work on both sides at N = ``--terms``: FElupe's body with
the card's branches as FElupe's finite-strain viscoelastic branches (tensortrax, in
requirements-bench.txt) beside ours, pruned and unpruned (``bench_viscous_felupe``).

``--protocol``: the whole protocol per mesh (the previous benchmark): DOFs, time steps,
Newton iterations per step, seconds per Newton iteration split into constitutive update,
assembly and linear solve (protocol averages), the total time and the claim-8 temperatures.
``--protocol --threads 1 2``: the whole protocol once per number of material threads
(``membrane.solver.threads``) in one process: wall and CPU time, the material update per
iteration (wall, and CPU summed over the threads), the ratios, and whether the claim-8
temperatures are bitwise those of the first thread count.

The material is a Prony series built here from the virtual truth
(``smpvisco.synthetic.truth_response.dense_prony`` with ``--terms`` log-uniform terms over the
truth's spectral range, G_eq and kappa from the paper's values in config.yaml ``paper:``)
and the truth's shift function (eq. 10); the pipeline later feeds the identified prony.json.

    .venv/bin/python benchmarks/bench_membrane.py                       # iteration ratios
    .venv/bin/python benchmarks/bench_membrane.py --viscous-felupe --meshes mesh mesh_fine
    .venv/bin/python benchmarks/bench_membrane.py --protocol --meshes mesh
    .venv/bin/python benchmarks/bench_membrane.py --protocol --meshes mesh_ci --segments 1
    .venv/bin/python benchmarks/bench_membrane.py --protocol --meshes mesh --linear-solver pardiso
    .venv/bin/python benchmarks/bench_membrane.py --protocol --meshes mesh --threads 1 2

Prints tables; writes nothing unless ``--out DIR`` is given (then each run's artifacts).
The material backend is the compiled kernel; ``SMPVISCO_MATERIAL_BACKEND=numpy`` times the
NumPy reference route instead.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import statistics
import time
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as spla
import yaml
from snakemake.utils import validate

from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.fe.driver import aspect_recovery_metrics, build_membrane
from smpvisco.fe.mesh import build_block_cell
from smpvisco.fe.newton import (
    Factorization,
    SolverOptions,
    factorize,
    newton,
    pardiso_available,
)
from smpvisco.fe.output import write_run
from smpvisco.fe.problem import Problem
from smpvisco.fe.stepping import FESolveError, run_membrane_protocol
from smpvisco.mechanics import kernel
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.synthetic import truth_file, truth_response

ROOT = Path(__file__).resolve().parents[1]

# Meshes of the claim-8 convergence study beside config.yaml's mesh (512 hexahedra) and
# mesh_fine (2,048): the fine mesh with two layers, and the fine mesh refined once more.
# Used when the config does not define them (``--meshes mesh_finest`` etc.).
STUDY_MESHES = {
    "mesh_fine_2layers": {"n_theta": 16, "n_radial": 8, "layers": 2},  # 4,096 hexahedra
    "mesh_finest": {"n_theta": 32, "n_radial": 16, "layers": 1},  # 8,192 hexahedra
}


def material_card(terms: int, paper: dict) -> dict:
    spec = truth_file.load_truth(ROOT / "data/reference/virtual_nafion.yaml")
    card = truth_response.dense_prony(spec, terms)
    card["G_eq"] = float(paper["G_eq"])
    card["kappa"] = float(paper["kappa"])
    return card


def bench_orderings(problem, protocol_strain=-0.25, repeats=3):
    """Time splu with several column orderings on the tangent after a compression."""
    cell = problem.cell
    state = problem.constitutive.initial_state((cell.n_elements, problem.disc.n_quad))
    a = np.zeros(problem.n)
    pv = problem.prescribed_values(-0.01 * cell.geometry.thickness)
    res = newton(problem, a, pv, state, 1.0)
    K = res.evaluation.K
    out = {}
    for spec in ("COLAMD", "MMD_AT_PLUS_A", "MMD_ATA", "NATURAL"):
        for sym in (False, True):
            kw = {"permc_spec": spec}
            if sym:
                kw.update(diag_pivot_thresh=0.0, options={"SymmetricMode": True})
            t0 = time.perf_counter()
            for _ in range(repeats):
                lu = spla.splu(K, **kw)
            t = (time.perf_counter() - t0) / repeats
            out[f"{spec}{'+sym' if sym else ''}"] = (t, lu.L.nnz + lu.U.nnz)
    return out


class _WallTimed:
    """The material update with its wall time summed (the FE timers count CPU time, which
    with several threads is the sum over them)."""

    def __init__(self, isochoric):
        self.isochoric, self.wall = isochoric, 0.0

    def __call__(self, *args):
        t0 = time.perf_counter()
        out = self.isochoric(*args)
        self.wall += time.perf_counter() - t0
        return out


def run_one(section, card, mesh_key, segments, out_dir=None, *, threads=None):
    sec = copy.deepcopy(section)
    if segments:
        sec["protocol"]["segments"] = sec["protocol"]["segments"][:segments]
    problem, protocol, shift, options = build_membrane(sec, card, mesh_key, threads=threads)
    timed = _WallTimed(problem.constitutive.isochoric)
    problem = dataclasses.replace(
        problem, constitutive=dataclasses.replace(problem.constitutive, isochoric=timed)
    )
    t0, cpu0 = time.perf_counter(), time.process_time()
    status = "completed"
    try:
        run = run_membrane_protocol(
            problem,
            protocol,
            shift,
            dataclasses.replace(
                options, breakpoints_C=sec.get("output", {}).get("recovery_snapshots_C", [])
            ),
        )
    except FESolveError as exc:
        run, status = exc.run, f"failed: {exc}"
    total, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    if out_dir is not None:
        write_run(run, Path(out_dir) / mesh_key)
    t = problem.timers
    steps = len(run.steps) - 1
    iters = max(t.newton_iterations, 1)
    return {
        "mesh": mesh_key,
        "hexahedra": problem.cell.n_elements,
        "dofs": problem.n,
        "steps": steps,
        "newton_per_step": t.newton_iterations / max(steps, 1),
        "s_per_iteration": (t.constitutive + t.assembly + t.solve) / iters,
        "constitutive": t.constitutive / iters,
        "constitutive_wall": timed.wall / iters,
        "assembly": t.assembly / iters,
        "solve": t.solve / iters,
        "eigen_total": t.eigen,
        "total_s": total,
        "cpu_s": cpu,
        "status": status,
        "recovery": aspect_recovery_metrics(run, sec),
        "switches": [b for b in run.branch_switches if b["accepted"]],
        "problem": problem,
    }


def bench_threads(section, card, args):
    """The whole protocol on each mesh with each of ``--threads`` material threads, in one
    process: wall and CPU time, the material update per Newton iteration (wall and CPU,
    the latter summed over threads), the ratios to the first thread count, and whether the
    claim-8 temperatures and hole aspect ratios are bitwise those of the first run."""
    keys = ("onset_C", "most_open_C", "most_closed_C", "complete_C")
    keys += ("aspect_start", "aspect_open", "aspect_closed", "aspect_end")
    for mesh_key in args.meshes:
        rows = [run_one(section, card, mesh_key, 0, threads=t) for t in args.threads]
        first = rows[0]
        for t, row in zip(args.threads, rows, strict=True):
            same = all(row["recovery"].get(k) == first["recovery"].get(k) for k in keys)
            print(
                f"{mesh_key:>10} threads {t}: wall {row['total_s']:.1f} s, CPU "
                f"{row['cpu_s']:.1f} s (cores obtained, CPU/wall, "
                f"{row['cpu_s'] / row['total_s']:.2f}), Newton iterations "
                f"{row['problem'].timers.newton_iterations}"
                f"; material per iteration wall {row['constitutive_wall']:.4f} s, CPU "
                f"{row['constitutive']:.4f} s; wall ratio {first['total_s'] / row['total_s']:.2f}"
                f", material wall ratio "
                f"{first['constitutive_wall'] / row['constitutive_wall']:.2f} (threads "
                f"{args.threads[0]} / {t}); {row['status']}; claim-8 "
                + ", ".join(f"{k} {row['recovery'].get(k)!r}" for k in keys[:4])
                + f"; bitwise as threads {args.threads[0]}: {same}",
                flush=True,
            )


def _cpu_time(fn):
    """CPU seconds of the process spent in one call of fn()."""
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def _cpu_median(fn, repeats):
    """Median CPU time of fn() over ``repeats`` calls (after one untimed call)."""
    fn()
    return statistics.median(_cpu_time(fn) for _ in range(repeats))


def interleaved(ours, theirs, repeats):
    """Time ours() and theirs() alternately (ABAB..., after one untimed call each), so that
    a change of the machine's load hits both alike.

    Returns
    -------
    dict
        Median CPU seconds of each ("ours", "theirs"), the median of the per-pair ratios
        ours / theirs ("ratio") and their median absolute deviation ("mad").
    """
    ours()
    theirs()
    pairs = [(_cpu_time(ours), _cpu_time(theirs)) for _ in range(repeats)]
    ratios = [a / b for a, b in pairs]
    ratio = statistics.median(ratios)
    return {
        "ours": statistics.median(a for a, _ in pairs),
        "theirs": statistics.median(b for _, b in pairs),
        "ratio": ratio,
        "mad": statistics.median(abs(r - ratio) for r in ratios),
    }


def compressed_state(problem, strain, dt):
    """Reduced unknowns, prescribed values and history after a thickness compression."""
    cell = problem.cell
    state = problem.constitutive.initial_state((cell.n_elements, problem.disc.n_quad))
    a = np.zeros(problem.n)
    for fraction in np.linspace(0.25, 1.0, 4):  # four increments, as the protocol would
        pv = problem.prescribed_values(fraction * strain * cell.geometry.thickness)
        res = newton(problem, a, pv, state, dt)
        if not res.converged:
            raise RuntimeError(f"benchmark state did not converge: {res.message}")
        a, state = res.a, res.evaluation.state
    return a, pv, state


def ours_iteration(problem, point, dt, repeats):
    """CPU seconds of one Newton iteration of ours: a dict with the material update, the
    whole evaluation (compiled assembly, and the NumPy reference route for comparison) and
    factorisation + solve by SuperLU and (when installed) by PARDISO, analysis reused."""
    a, pv, state = point
    problem.timers.constitutive = 0.0
    n0 = problem.timers.evaluations

    def evaluate():
        return problem.evaluate(a, pv, state, dt)

    out = {"evaluate": _cpu_median(evaluate, repeats)}
    out["material"] = problem.timers.constitutive / max(problem.timers.evaluations - n0, 1)
    reference = dataclasses.replace(problem, assembly="numpy")
    out["evaluate_numpy"] = _cpu_median(
        lambda: reference.evaluate(a, pv, state, dt), max(1, repeats // 2)
    )
    ev = evaluate()
    for solver in ("superlu", "pardiso"):
        if solver == "pardiso" and not pardiso_available():
            continue
        options = SolverOptions.from_dict({"linear_solver": solver})
        out[solver] = _cpu_median(lambda o=options: factorize(ev.K, o).solve(ev.r), repeats)
    return out


def felupe_solvers():
    """FElupe's linear solvers: its default (``scipy.sparse.linalg.spsolve``: SuperLU with
    COLAMD and partial pivoting), SuperLU as ours calls it (``fe.newton.Factorization``:
    MMD_AT_PLUS_A, symmetric mode, diagonal pivots) and, where pypardiso is installed,
    PARDISO (``pypardiso.spsolve``, FElupe's own recommendation for speed)."""
    solvers = {
        "default": spla.spsolve,
        "superlu_as_ours": lambda A, b: Factorization(A.tocsc()).solve(np.ravel(b)),
    }
    if pardiso_available():
        import pypardiso

        solvers["pardiso"] = pypardiso.spsolve
    return solvers


def felupe_iteration(problem, displacement, shear, bulk, solver=None, *, branches=None):
    """One FElupe Newton iteration (assembly, solve) on the same mesh and state:
    (iteration, assembly, free DOFs) with the first two as callables, or None when FElupe is
    not installed. ``solver``: ``solver(K11, b)`` (default: FElupe's, scipy's spsolve).
    ``branches`` = (G_i, tau_i, dt_r): the neo-Hooke body plus one viscous branch per term
    (:func:`_felupe_prony`), else the neo-Hooke body of modulus ``shear`` alone.

    Boundary conditions as ours without the periodic constraints: the thickness fixed at the
    bottom face and prescribed at the top (z only), in-plane rigid motions removed by one
    bottom node fixed in x, y and a second one in y; every other DOF is free, as in ours."""
    try:
        import felupe as fem
    except ImportError:
        return None
    from skfem.io.meshio import HEX_MAPPING

    cell = problem.cell
    cells = cell.mesh.t[np.array(HEX_MAPPING[:8])].T
    mesh = fem.Mesh(cell.mesh.p.T.copy(), np.ascontiguousarray(cells), "hexahedron")
    region = fem.RegionHexahedron(mesh)
    field = fem.FieldContainer([fem.Field(region, dim=3)])
    field[0].values[:] = displacement
    if branches is None:
        body = fem.SolidBodyNearlyIncompressible(fem.NeoHooke(mu=shear), field, bulk=bulk)
    else:
        umat, statevars = _felupe_prony(shear, branches, region)
        if umat is None:
            return None
        body = fem.SolidBodyNearlyIncompressible(umat, field, bulk=bulk, statevars=statevars)
    z = mesh.points[:, 2]
    bottom, top = np.isclose(z, z.min()), np.isclose(z, z.max())
    first, second = np.flatnonzero(bottom)[[0, -1]]
    pin = np.zeros_like(bottom)
    pin[first] = True
    roller = np.zeros_like(bottom)
    roller[second] = True
    boundaries = {
        "bottom": fem.Boundary(field[0], mask=bottom, skip=(1, 1, 0)),
        "top": fem.Boundary(field[0], mask=top, skip=(1, 1, 0)),
        "pin": fem.Boundary(field[0], mask=pin, skip=(0, 0, 1)),
        "roller": fem.Boundary(field[0], mask=roller, skip=(1, 0, 1)),
    }
    # FElupe returns (prescribed, active): dof0 first
    dof0, dof1 = fem.dof.partition(field, boundaries)
    solve = solver or spla.spsolve

    def assemble():
        r = body.assemble.vector(field)
        K = body.assemble.matrix(field)
        return r, K

    def iteration():
        r, K = assemble()
        system = fem.solve.partition(field, K, dof1, dof0, r)
        return fem.solve.solve(*system, solver=solve)

    return iteration, assemble, int(dof1.size)


def _prony_shutov_energy(C, statevars, shear_eq, shears, viscosities, dtime):
    """Strain energy and new state of a neo-Hooke solid with one finite-strain viscoelastic
    branch per term (FElupe's ``finite_strain_viscoelastic``, Shutov, Landgraf & Ihlemann
    2013: explicit update of C_i, unimodular), written for several branches; tensortrax
    differentiates it for stress and tangent."""
    from tensortrax.math import concatenate, trace
    from tensortrax.math.linalg import det, inv
    from tensortrax.math.special import from_triu_1d, triu_1d

    iso = det(C) ** (-1 / 3)
    energy = shear_eq / 2 * (iso * trace(C) - 3)
    states = []
    for i, (mu, eta) in enumerate(zip(shears, viscosities, strict=True)):
        Ci = from_triu_1d(statevars[6 * i : 6 * i + 6], like=C) + (mu / eta * dtime) * (iso * C)
        Ci = det(Ci) ** (-1 / 3) * Ci
        energy = energy + mu / 2 * (iso * trace(C @ inv(Ci)) - 3)
        states.append(triu_1d(Ci))
    return energy, concatenate(states, axis=0)


def _felupe_prony(shear_eq, branches, region):
    """FElupe material and virgin state of ``_prony_shutov_energy`` (automatic
    differentiation by tensortrax, FElupe's route for materials with state), or (None, None)
    when tensortrax is not installed. The state is the virgin one (C_i = 1), not our
    compressed history: the cost of an evaluation does not depend on the values."""
    try:
        import felupe as fem
        import tensortrax  # noqa: F401  (FElupe's Hyperelastic needs it)
    except ImportError:
        return None, None
    shears, tau, dt = branches
    umat = fem.Hyperelastic(
        _prony_shutov_energy,
        nstatevars=6 * len(shears),
        shear_eq=float(shear_eq),
        shears=np.asarray(shears, dtype=float),
        viscosities=np.asarray(shears, dtype=float) * np.asarray(tau, dtype=float),
        dtime=float(dt),
    )
    upper = np.tile([1.0, 0.0, 0.0, 1.0, 0.0, 1.0], len(shears))  # triu order of C_i = 1
    statevars = np.broadcast_to(
        upper[:, None, None], (upper.size, region.quadrature.npoints, region.mesh.ncells)
    ).copy()
    return umat, statevars


def bench_viscous_felupe(section, paper, args):
    """The same work on both sides: ours with the N-term card (pruned as in the protocol,
    and every branch through the full update) against FElupe's Q1/P0 body with the
    equilibrium neo-Hooke part and N finite-strain viscoelastic branches (tensortrax AD,
    FElupe's route for viscoelastic materials; SuperLU as ours on both sides), one thread,
    alternated pairs. FElupe's branches integrate another flow rule (Shutov's explicit
    update), so the work is the same in kind (N branch updates with their tangents at
    every Gauss point), not operation for operation."""
    warm_up()
    for mesh_key in args.meshes:
        card = material_card(args.terms, paper)
        problem, _, _, _ = build_membrane(section, card, mesh_key, threads=1)
        point = compressed_state(problem, -0.02, args.dt)
        fe = felupe_iteration(
            problem,
            problem.displacement(*point[:2]),
            float(card["G_eq"]),
            float(card["kappa"]),
            felupe_solvers()["superlu_as_ours"],
            branches=(card["G"], card["tau"], args.dt),
        )
        if fe is None:
            print("FElupe or tensortrax not installed (requirements-bench.txt)")
            return
        mat = ViscoelasticMaterial(
            float(card["G_eq"]),
            float(card["kappa"]),
            np.asarray(card["G"]),
            np.asarray(card["tau"]),
        )
        full = dataclasses.replace(
            problem, constitutive=constitutive_from_material(mat, prune=False)
        )
        for name, ours in (("pruned", problem), ("every branch full update", full)):
            pair = interleaved(_our_iteration(ours, point, args.dt), fe[0], max(args.repeats, 5))
            print(
                f"{mesh_key:>10} N = {args.terms} ours ({name}) {pair['ours']:.4f} s, FElupe with "
                f"{args.terms} viscous branches ({fe[2]} DOFs) {pair['theirs']:.4f} s, ratio "
                f"{pair['ratio']:.3f} (MAD {pair['mad']:.3f})",
                flush=True,
            )


def warm_up():
    """Compile or load (numba's disk cache) the material and assembly kernels; print both."""
    material = kernel.warm_up()
    t0 = time.perf_counter()
    cell = build_block_cell(n=1, size=1.0, thickness=0.5)
    mat = ViscoelasticMaterial(1.0, 100.0, np.array([1.0]), np.array([1.0]))
    problem = Problem.build(cell, constitutive_from_material(mat))
    state = problem.constitutive.initial_state((cell.n_elements, problem.disc.n_quad))
    problem.evaluate(np.zeros(problem.n), problem.prescribed_values(-0.01), state, 1.0)
    assembly = time.perf_counter() - t0
    print(
        f"kernel load/compile: material {material:.2f} s, assembly {assembly:.2f} s "
        "(paid once per process; compiled once per checkout, cached in __pycache__)"
    )


def bench_iterations(section, paper, args):
    """Print seconds per Newton iteration of ours and FElupe's, and their ratios: one row
    per FElupe solver (its default, and at its best: SuperLU as ours calls it, PARDISO on
    both sides where pypardiso is installed)."""
    warm_up()
    print(
        f"per Newton iteration, CPU s of one thread: the split of ours medians of "
        f"{args.repeats}; ours (material + assembly + solve) and FElupe (assembly + solve) "
        f"timed alternately, {max(args.repeats, 5)} pairs per row: medians, median of the "
        "pair ratios and its median absolute deviation (MAD)"
    )
    for mesh_key in args.meshes:
        for terms in (0, args.terms):
            card = material_card(terms, paper) if terms else _elastic_card(paper)
            problem, _, _, _ = build_membrane(section, card, mesh_key, threads=1)
            point = compressed_state(problem, -0.02, args.dt)
            t = ours_iteration(problem, point, args.dt, args.repeats)
            print(_iteration_line(mesh_key, problem, terms, t), flush=True)
            for name, solver in felupe_solvers().items():
                fe = felupe_iteration(
                    problem,
                    problem.displacement(*point[:2]),
                    problem.constitutive.shear_modulus,
                    problem.constitutive.bulk_modulus,
                    solver,
                )
                if fe is None:
                    break
                ours_solver = "pardiso" if name == "pardiso" else "superlu"
                pair = interleaved(
                    _our_iteration(problem, point, args.dt, ours_solver),
                    fe[0],
                    max(args.repeats, 5),
                )
                print(
                    f"{'':>10} FElupe {name:>15} ({fe[2]} DOFs, assembly "
                    f"{_cpu_median(fe[1], args.repeats):.4f} s): ours ({ours_solver}) "
                    f"{pair['ours']:.4f} s, FElupe {pair['theirs']:.4f} s, ratio "
                    f"{pair['ratio']:.2f} (MAD {pair['mad']:.2f})",
                    flush=True,
                )


def _our_iteration(problem, point, dt, linear_solver="superlu"):
    """One Newton iteration of ours (evaluation with the tangent, factorisation and solve)
    as a callable."""
    a, pv, state = point
    options = SolverOptions.from_dict({"linear_solver": linear_solver})

    def iteration():
        ev = problem.evaluate(a, pv, state, dt)
        return factorize(ev.K, options).solve(ev.r)

    return iteration


def _iteration_line(mesh_key, problem, terms, t):
    """One table row: ours split into material, assembly and SuperLU (and PARDISO)."""
    assembly = t["evaluate"] - t["material"]
    ours = t["evaluate"] + t["superlu"]
    line = (
        f"{mesh_key:>10} hex {problem.cell.n_elements:5d} N = {terms:2d}: ours {ours:.4f} s "
        f"(material {t['material']:.4f}, assembly {assembly:.4f} [NumPy route "
        f"{t['evaluate_numpy'] - t['material']:.4f}], SuperLU {t['superlu']:.4f}; "
        f"{problem.n} DOFs)"
    )
    if terms:
        points = problem.cell.n_elements * problem.disc.n_quad
        line += (
            f"; material per branch-point {t['material'] / (terms * points) * 1e9:.0f} ns"
            f" ({terms} branches x {points} points)"
        )
    if "pardiso" in t:
        line += f"; with PARDISO {t['evaluate'] + t['pardiso']:.4f} s (solve {t['pardiso']:.4f})"
    return line


class _Captured:
    """The material call with its arguments kept (F, state, dt) of the last evaluation."""

    def __init__(self, isochoric):
        self.isochoric, self.args = isochoric, None

    def __call__(self, F, state, dt, tangent):
        self.args = (F.copy(), state, dt)
        return self.isochoric(F, state, dt, tangent)


def material_floor(section, paper, args):
    """Cost of the material update per branch and point on the benchmark state, by route:
    as the FE calls it (pruned, with the tangent), without the tangent, every branch
    through the full update (no pruning) and every branch frozen (the elastic sum: reading
    and summing a branch's state, the bookkeeping floor of a branch-point)."""
    warm_up()
    for mesh_key in args.meshes:
        card = material_card(args.terms, paper)
        problem, _, _, _ = build_membrane(section, card, mesh_key, threads=1)
        a, pv, state = compressed_state(problem, -0.02, args.dt)
        captured = _Captured(problem.constitutive.isochoric)
        probe = dataclasses.replace(
            problem, constitutive=dataclasses.replace(problem.constitutive, isochoric=captured)
        )
        probe.evaluate(a, pv, state, args.dt)
        dt = captured.args[2]
        mat = ViscoelasticMaterial(
            float(card["G_eq"]),
            float(card["kappa"]),
            np.asarray(card["G"]),
            np.asarray(card["tau"]),
        )
        points = problem.cell.n_elements * problem.disc.n_quad
        k = np.asarray(dt).max() / (2.0 * mat.tau)
        active = int(np.count_nonzero((k > 1e-9) & (k <= 1e9)))
        routes = {
            "as the FE calls it (pruned, tangent)": (constitutive_from_material(mat), True),
            "pruned, no tangent": (constitutive_from_material(mat), False),
            "every branch full update, tangent": (
                constitutive_from_material(mat, prune=False),
                True,
            ),
            "every branch frozen (elastic sum)": (
                constitutive_from_material(mat, k_frozen=np.inf),
                True,
            ),
        }
        print(
            f"{mesh_key}: {points} points x {mat.n_branches} branches, {active} active at "
            f"dt_r = {args.dt} s (k = dt_r / 2 tau in (1e-9, 1e9])"
        )
        for name, (constitutive, tangent) in routes.items():
            seconds = _cpu_median(
                lambda c=constitutive, t=tangent, x=captured.args: c.isochoric(*x, t),
                args.repeats,
            )
            per = seconds / (points * mat.n_branches) * 1e9
            line = f"    {name:>38}: {seconds:.4f} s, {per:.0f} ns per branch-point"
            if "pruned" in name and active:
                line += f", {seconds / (points * active) * 1e9:.0f} ns per active branch-point"
            print(line, flush=True)


def _elastic_card(paper):
    """N = 0: the equilibrium neo-Hookean solid of the card (shift irrelevant)."""
    card = material_card(2, paper)
    card["G"], card["tau"] = [], []
    return card


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "config.yaml"))
    parser.add_argument("--protocol", action="store_true", help="run whole protocols")
    parser.add_argument("--meshes", nargs="+", default=None)
    parser.add_argument(
        "--segments",
        nargs="+",
        type=int,
        default=[0, 0, 1],
        help="protocol segments per mesh (0 = all); default: the fine mesh only compresses",
    )
    parser.add_argument("--terms", type=int, default=27)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--dt", type=float, default=5.0, help="reduced-time increment, s")
    parser.add_argument("--out", default=None)
    parser.add_argument("--orderings", action="store_true", help="also time splu orderings")
    parser.add_argument(
        "--material-floor",
        action="store_true",
        help="the material update per branch-point by route (pruned, no tangent, full, frozen)",
    )
    parser.add_argument(
        "--viscous-felupe",
        action="store_true",
        help="FElupe with the card's branches as viscous branches beside ours (same work)",
    )
    parser.add_argument(
        "--threads",
        nargs="+",
        type=int,
        default=None,
        help="with --protocol: the whole protocol once per material thread count (e.g. 1 2)",
    )
    parser.add_argument(
        "--linear-solver", choices=["superlu", "pardiso"], default=None, help="protocol runs"
    )
    args = parser.parse_args(argv)
    config = yaml.safe_load(Path(args.config).read_text())
    # as the Snakefile sees it: the schema fills the defaults (the default mesh among them)
    validate(config, schema=str(ROOT / "workflow/schemas/config.schema.yaml"))
    section = {**STUDY_MESHES, **config["membrane"]}
    if args.material_floor:
        args.meshes = args.meshes or ["mesh", "mesh_fine"]
        material_floor(section, config["paper"], args)
        return
    if args.viscous_felupe:
        args.meshes = args.meshes or ["mesh"]
        bench_viscous_felupe(section, config["paper"], args)
        return
    if not args.protocol:
        args.meshes = args.meshes or ["mesh", "mesh_fine"]
        bench_iterations(section, config["paper"], args)
        return
    args.meshes = args.meshes or ["mesh_ci", "mesh", "mesh_fine"]
    warm_up()
    if args.linear_solver:
        section["solver"] = {**section.get("solver", {}), "linear_solver": args.linear_solver}
    card = material_card(args.terms, config["paper"])
    if args.threads:
        bench_threads(section, card, args)
        return
    segs = args.segments + [args.segments[-1]] * (len(args.meshes) - len(args.segments))
    rows = []
    for mesh_key, n_seg in zip(args.meshes, segs, strict=False):
        row = run_one(section, card, mesh_key, n_seg, args.out)
        rows.append(row)
        print(
            f"{row['mesh']:>10} hex {row['hexahedra']:6d} dofs {row['dofs']:7d} "
            f"steps {row['steps']:4d} newton/step {row['newton_per_step']:4.2f} "
            f"s/iter {row['s_per_iteration']:.4f} (material {row['constitutive']:.4f}, "
            f"assembly {row['assembly']:.4f}, solve {row['solve']:.4f}) "
            f"eigen {row['eigen_total']:.1f} s total {row['total_s']:.1f} s "
            f"(CPU {row['cpu_s']:.1f} s)  "
            f"segments {n_seg or 'all'}  {row['status']}",
            flush=True,
        )
        rec = row["recovery"]
        if "onset_C" in rec:
            print(
                "            recovery: onset {onset_C:.1f}, most open {most_open_C:.1f}, "
                "most closed {most_closed_C:.1f}, complete {complete_C:.1f} degC "
                "(paper {paper}); hole aspect ratio start {aspect_start:.3f}, "
                "most open {aspect_open:.3f}, most closed {aspect_closed:.3f}, "
                "end {aspect_end:.3f}".format(**rec, paper=config["paper"]["membrane_sequence_C"])
            )
        for b in row["switches"]:
            print(f"            branch switch at strain {b['strain']:.4f} ({b['segment']})")
        if args.orderings:
            for name, (t, nnz) in bench_orderings(row["problem"]).items():
                print(f"            splu {name:>20}: {t:.4f} s, nnz(L+U) {nnz}")
    if len(rows) > 1:
        d = np.log([r["dofs"] for r in rows])
        s = np.log([r["s_per_iteration"] for r in rows])
        print(f"cost per iteration ~ DOFs^{np.polyfit(d, s, 1)[0]:.2f}")


if __name__ == "__main__":
    main()
