"""Benchmark of the FE membrane: cost per Newton iteration and of the whole protocol.

For each mesh: DOFs, time steps, Newton iterations per step, seconds per Newton iteration
split into constitutive update, assembly and linear solve, and the total time. The material
is a Prony series built here from the virtual truth (``smpvisco.synthetic.virtual.dense_prony`` with
``--terms`` log-uniform terms over the truth's spectral range, G_eq and kappa from the
paper's values in config.yaml ``paper:``) and the truth's shift function (eq. 10); the
pipeline later feeds the identified prony.json instead.

Also measures the SuperLU column orderings on the tangent of the buckled state.

    .venv/bin/python benchmarks/bench_membrane.py                      # ci + default full,
    .venv/bin/python benchmarks/bench_membrane.py --meshes mesh_ci --segments 1

Prints a table; writes nothing unless ``--out DIR`` is given (then each run's artifacts).
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as spla
import yaml

from smpvisco.fe.driver import build_membrane, recovery_metrics
from smpvisco.fe.newton import newton
from smpvisco.fe.output import write_run
from smpvisco.fe.stepping import FESolveError, run_protocol
from smpvisco.synthetic import virtual

ROOT = Path(__file__).resolve().parents[1]


def material_card(terms: int, paper: dict) -> dict:
    spec = virtual.load_truth(ROOT / "data/reference/virtual_nafion.yaml")
    card = virtual.dense_prony(spec, terms)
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


def run_one(section, card, mesh_key, segments, out_dir=None):
    sec = copy.deepcopy(section)
    if segments:
        sec["protocol"]["segments"] = sec["protocol"]["segments"][:segments]
    problem, protocol, shift, options = build_membrane(sec, card, mesh_key)
    t0 = time.perf_counter()
    status = "completed"
    try:
        run = run_protocol(
            problem,
            protocol,
            shift,
            breakpoints_C=sec.get("output", {}).get("recovery_snapshots_C", []),
            **options,
        )
    except FESolveError as exc:
        run, status = exc.run, f"failed: {exc}"
    total = time.perf_counter() - t0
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
        "assembly": t.assembly / iters,
        "solve": t.solve / iters,
        "eigen_total": t.eigen,
        "total_s": total,
        "status": status,
        "recovery": recovery_metrics(run, sec),
        "switches": [b for b in run.branch_switches if b["accepted"]],
        "problem": problem,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "config.yaml"))
    parser.add_argument("--meshes", nargs="+", default=["mesh_ci", "mesh", "mesh_fine"])
    parser.add_argument(
        "--segments",
        nargs="+",
        type=int,
        default=[0, 0, 1],
        help="protocol segments per mesh (0 = all); default: the fine mesh only compresses",
    )
    parser.add_argument("--terms", type=int, default=27)
    parser.add_argument("--out", default=None)
    parser.add_argument("--orderings", action="store_true", help="also time splu orderings")
    args = parser.parse_args(argv)
    config = yaml.safe_load(Path(args.config).read_text())
    section = config["membrane"]
    card = material_card(args.terms, config["paper"])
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
            f"eigen {row['eigen_total']:.1f} s total {row['total_s']:.1f} s  "
            f"segments {n_seg or 'all'}  {row['status']}",
            flush=True,
        )
        rec = row["recovery"]
        if "onset_C" in rec:
            print(
                "            recovery: onset {onset_C:.1f}, most open {most_open_C:.1f}, "
                "most closed {most_closed_C:.1f}, complete {complete_C:.1f} degC "
                "(paper {paper})".format(**rec, paper=config["paper"]["membrane_sequence_C"])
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
