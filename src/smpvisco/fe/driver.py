"""One call from the ``membrane:`` config section and the Prony material card to artifacts.

``run_membrane(section, card, out_dir)`` builds the unit cell (``mesh.geometry_from_config``),
the material (``ViscoelasticMaterial.from_prony`` + the card's ``ShiftFunction``), the
protocol (``smpvisco.mechanics.protocols.build_protocol`` on ``section["protocol"]``), runs it
(``stepping.run_membrane_protocol``), and writes the XDMF time series, steps.csv, holes.csv,
branch_switches.json and metrics.json (``output``). The recovery metric of claim 8 is
evaluated on the segment named ``section["recovery_segment"]`` from the mean hole aspect
ratio (``holes.recovery_sequence``). A run that fails still writes everything up to its
last converged step (status "failed" in metrics.json) and then raises ``FESolveError``.
"""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

from smpvisco.core.errors import InputError
from smpvisco.core.io import atomic_write_json
from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.fe.buckling import BucklingOptions
from smpvisco.fe.holes import alternating_pattern, aspect_heating_curve, recovery_sequence
from smpvisco.fe.mesh import build_unit_cell, membrane_geometry, write_mesh
from smpvisco.fe.newton import SolverOptions
from smpvisco.fe.output import holes_frame, steps_frame, write_run
from smpvisco.fe.problem import Problem
from smpvisco.fe.stepping import (
    FESolveError,
    MembraneSolveOptions,
    SteppingOptions,
    run_membrane_protocol,
)
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import build_protocol

SOURCE = "config.yaml:membrane"


def _options(cls, section, key):
    if cls is SolverOptions:  # checks the value types itself, naming the key
        return cls.from_dict(section.get(key), source=f"{SOURCE}.{key}")
    try:
        return cls.from_dict(section.get(key))
    except (TypeError, ValueError) as exc:
        raise InputError(SOURCE, str(exc), key) from None


def build_membrane(section: dict, card: dict, mesh_key: str = "mesh", *, threads=None):
    """(problem, protocol, shift, MembraneSolveOptions) of the config section and the card.

    ``threads`` (e.g. the cores Snakemake gave the job) overrides ``solver.threads``.
    """
    cell = build_unit_cell(membrane_geometry(section, mesh_key, SOURCE))
    mat = ViscoelasticMaterial.from_prony(card)
    options = MembraneSolveOptions(
        stepping=_options(SteppingOptions, section, "stepping"),
        solver=_options(SolverOptions, section, "solver"),
        buckling=_options(BucklingOptions, section, "buckling"),
    )
    mat_opts = dict(section.get("material", {}) or {})
    mat_opts["threads"] = int(threads) if threads is not None else options.solver.threads
    constitutive = constitutive_from_material(mat, **mat_opts)
    problem = Problem.build(cell, constitutive, in_plane=section.get("in_plane", "fixed"))
    protocol = build_protocol("membrane", section["protocol"], source=f"{SOURCE}.protocol")
    shift = ShiftFunction.from_dict(card["shift"])
    return problem, protocol, shift, options


def pattern_metrics(holes, segments) -> dict:
    """Hole shapes at the end of each named segment: mean aspect ratio, whether the holes
    form the alternating-ellipse pattern (neighbours perpendicular), and the area ratio."""
    out = {}
    for name in segments:
        part = holes[holes["segment"] == name]
        if part.empty:
            continue
        last = part[part["step"] == part["step"].max()].sort_values("hole")
        out[name] = {
            "temperature_C": float(last["temperature_C"].iloc[0]),
            "aspect_ratio_mean": float(last["aspect_ratio"].mean()),
            "aspect_ratio_min": float(last["aspect_ratio"].min()),
            "alternating": bool(alternating_pattern(last["orientation_deg"].to_numpy())),
            "area_ratio_mean": float(last["area_ratio"].mean()),
        }
    return out


def aspect_recovery_metrics(run, section: dict) -> dict:
    """Claim 8's recovery of a membrane run: the recovery sequence of the mean hole aspect
    ratio on the segment ``recovery_segment`` (``smpvisco.fe.holes.recovery_sequence``). Not
    the strain recovery of a strip (``smpvisco.analysis.claims.recovery.recovery_metrics``)."""
    seg = section.get("recovery_segment", "heat")
    holes = holes_frame(run)
    curve = aspect_heating_curve(holes, seg)
    if curve is None:
        return {"recovery_segment": seg, "note": "segment not reached"}
    ref = float(holes[holes["step"] == 0]["aspect_ratio"].mean())
    opts = dict(section.get("recovery_metric", {}) or {})
    out = recovery_sequence(*curve, aspect_reference=ref, **opts)
    out["recovery_segment"] = seg
    out["aspect_reference"] = ref
    return out


def run_membrane(
    section: dict, card: dict, out_dir, mesh_key: str = "mesh", progress=None, *, threads=None
):
    """Run the membrane protocol and write its artifacts; returns the metrics dict
    (``threads`` as in :func:`build_membrane`)."""
    problem, protocol, shift, options = build_membrane(section, card, mesh_key, threads=threads)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_mesh(problem.cell, out / "mesh.vtu")
    breakpoints = section.get("output", {}).get("recovery_snapshots_C", [])
    every = int(section.get("output", {}).get("snapshot_every", 0))
    error = None
    try:
        run = run_membrane_protocol(
            problem,
            protocol,
            shift,
            replace(options, breakpoints_C=breakpoints),
            snapshot_every=every,
            progress=progress,
        )
    except FESolveError as exc:
        run, error = exc.run, exc
    write_run(run, out)
    steps = steps_frame(run)
    timers = problem.timers.as_dict()
    metrics = {
        "status": run.status,
        "message": run.message,
        "mesh": mesh_key,
        "n_elements": problem.cell.n_elements,
        "n_dofs": problem.n,
        "n_steps": int(len(steps) - 1),
        "newton_iterations": int(steps["newton_iterations"].sum()),
        "mean_newton_iterations": float(steps["newton_iterations"].iloc[1:].mean()),
        "cutbacks": int(steps["cutbacks"].sum()),
        "wall_time_s": run.wall_time_s,
        "timers": timers,
        "branch_switches_accepted": sum(1 for b in run.branch_switches if b["accepted"]),
        "recovery": aspect_recovery_metrics(run, section),
        "pattern": pattern_metrics(
            holes_frame(run), [seg["name"] for seg in section["protocol"]["segments"]]
        ),
    }
    atomic_write_json(out / "branch_switches.json", run.branch_switches)
    atomic_write_json(out / "metrics.json", metrics)
    if error is not None:
        raise error
    return metrics, run


# Wall-time entries of the metrics: they differ from run to run, so a workflow job sends
# them to the timing log and not to its artifact (byte-reproducible results/).
TIMING_KEYS = ("wall_time_s", "timers")


def run_membrane_job(
    section: dict, card: dict, out_dir, *, mesh_key: str, progress, log, threads=None
):
    """:func:`run_membrane` as a workflow job runs it.

    Snakemake deletes the outputs of a failed job, so on an :class:`FESolveError` the last
    converged state is first copied to ``<out_dir>_failed`` (and logged), then the error
    propagates.

    Parameters
    ----------
    section, card, out_dir, mesh_key, progress, threads
        As for :func:`run_membrane` (``threads``: the job's threads, so that the material
        update uses no more cores than the scheduler gave the job).
    log : logging.Logger
        The job's log.

    Returns
    -------
    (dict, dict)
        The metrics without the timing entries (the artifact), and the timing entries.
    """
    try:
        metrics, _ = run_membrane(
            section, card, out_dir, mesh_key=mesh_key, progress=progress, threads=threads
        )
    except FESolveError:
        out = Path(out_dir)
        kept = out.with_name(out.name + "_failed")
        shutil.rmtree(kept, ignore_errors=True)
        shutil.copytree(out, kept)
        log.error("membrane run failed; last converged state kept in %s", kept)
        raise
    timings = {k: metrics[k] for k in TIMING_KEYS if k in metrics}
    return {k: v for k, v in metrics.items() if k not in TIMING_KEYS}, timings
