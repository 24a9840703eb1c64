"""Adaptive time stepping of the membrane through a thermo-mechanical protocol.

The protocol is a ``smpvisco.mechanics.protocols.Protocol`` (the segment kinds of the strip
simulations, reused as they are), read for the membrane as follows:

- ``strain_ramp``: the engineering strain of the thickness, eps = u_z(top) / t, goes
  linearly to ``strain_target`` (top face flat, u_z prescribed; in-plane free);
- ``temperature_ramp`` / ``hold`` with ``control: strain``: the thickness is held;
  with ``control: force``: the top face is traction-free (node by node, not only its
  resultant: the free membrane surface);
- ``release``: the top face becomes free and its nodal reactions R_0 (at the end of the
  previous segment) are ramped to zero, f_ext = (1 - s) R_0, s in [0, 1] over the segment.

Temperature enters the material only through the reduced-time increment of every step,
dt_r = int_{t_n}^{t_n+1} dt / a(T(t)) (T linear in t within a step), by the same quadrature
as the strip driver: ``smpvisco.identification.shift.reduced_time_increment``, composite
6-point Gauss-Legendre on sub-intervals over which log10 a changes by at most 0.25.

Step control: each step's size is bounded by ``max_strain_increment``,
``max_temperature_increment_C``, ``max_release_fraction`` and ``max_hold_fraction``; it is
multiplied by ``grow`` after a step that needed at most ``fast_iterations`` Newton
iterations and by ``cut`` after a failed one; more than ``max_cutbacks`` consecutive cuts
abort the run with ``FESolveError`` carrying the run up to the last converged step (the
caller writes it). The Newton start is the secant extrapolation of the last two
converged steps of the same segment. Optional breakpoint temperatures are hit exactly
(Fig. 8's recovery snapshots). Stability monitoring and branch switching: ``buckling``.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from smpvisco.core.options import options_from_mapping
from smpvisco.fe.buckling import BucklingOptions, switch_branch, unstable_modes
from smpvisco.fe.holes import hole_shapes
from smpvisco.fe.newton import Factorization, SolverOptions, newton
from smpvisco.fe.problem import Problem
from smpvisco.identification.shift import reduced_time_increment

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SteppingOptions:
    max_strain_increment: float = 0.005
    max_temperature_increment_C: float = 1.0
    max_release_fraction: float = 0.1
    max_hold_fraction: float = 0.1
    first_step_fraction: float = 0.5
    grow: float = 1.5
    cut: float = 0.5
    max_cutbacks: int = 8
    fast_iterations: int = 4
    predictor: str = "secant"

    @classmethod
    def from_dict(cls, d: dict | None) -> SteppingOptions:
        return options_from_mapping(cls, d, "stepping options")


@dataclass
class Snapshot:
    step: int
    time_s: float
    temperature_C: float
    label: str
    displacement: np.ndarray
    pressure: np.ndarray
    theta: np.ndarray


@dataclass
class MembraneRun:
    problem: Problem
    steps: list = field(default_factory=list)  # per accepted step: dict of metadata
    holes: list = field(default_factory=list)  # per accepted step and hole: dict
    snapshots: list = field(default_factory=list)
    branch_switches: list = field(default_factory=list)
    status: str = "running"
    message: str = ""
    wall_time_s: float = 0.0
    final_displacement: np.ndarray | None = None
    final_state: object = None
    final_a: np.ndarray | None = None
    final_problem: Problem | None = None


class FESolveError(RuntimeError):
    def __init__(self, message: str, run: MembraneRun):
        super().__init__(message)
        self.run = run


@dataclass
class _Current:
    a: np.ndarray
    state: object
    t: float
    T: float
    strain: float
    problem: Problem
    f_ext: np.ndarray | None = None
    a_prev: np.ndarray | None = None
    dt_prev: float = 0.0
    negative: int = 0
    pressure: np.ndarray | None = None
    theta: np.ndarray | None = None


def run_protocol(
    problem: Problem,
    protocol,
    shift=None,
    stepping: SteppingOptions | None = None,
    solver: SolverOptions | None = None,
    buckling: BucklingOptions | None = None,
    breakpoints_C=(),
    snapshot_every: int = 0,
    progress=None,
) -> MembraneRun:
    """Run ``protocol`` (a smpvisco.mechanics.protocols.Protocol) on the membrane ``problem``.

    ``problem`` must be built with a prescribed top (strain control); force-controlled
    segments switch to the traction-free top automatically.
    """
    stepping = stepping or SteppingOptions()
    solver = solver or SolverOptions()
    buckling = buckling or BucklingOptions()
    wall0 = time.perf_counter()
    cell = problem.cell
    thickness = cell.geometry.thickness
    n_q = problem.disc.n_quad
    problems = {"prescribed": problem}

    def get_problem(top):
        if top not in problems:
            problems[top] = problem.with_top(top)
        return problems[top]

    run = MembraneRun(problem=problem)
    cur = _Current(
        a=np.zeros(problem.n),
        state=problem.constitutive.initial_state((cell.n_elements, n_q)),
        t=0.0,
        T=float(protocol.initial_temperature_C),
        strain=0.0,
        problem=problem,
        pressure=np.zeros(cell.n_elements),
        theta=np.ones(cell.n_elements),
    )
    _record(run, cur, 0, "initial", "strain", 0, [], 0, 0.0, 0.0, None, False)
    run.snapshots.append(_snapshot(cur, 0, "initial"))
    step = 0
    for seg in protocol.segments:
        duration = float(seg.duration_s or 0.0)
        if seg.kind == "strain_ramp" and seg.strain_rate_per_s is not None:
            duration = abs(seg.strain_target - cur.strain) / seg.strain_rate_per_s
        T_start, eps_start = cur.T, cur.strain
        T_end = seg.temperature_target_C if seg.kind == "temperature_ramp" else T_start
        eps_end = seg.strain_target if seg.kind == "strain_ramp" else eps_start
        top = "prescribed" if seg.control == "strain" else "free"
        if top == "prescribed" and not cur.problem.dofmap.top_controlled:
            raise FESolveError(
                f"segment {seg.name!r}: strain control after the top face was released is "
                "not supported (the free top face is not flat)",
                run,
            )
        new_problem = get_problem(top)
        if new_problem is not cur.problem:
            pv_old = cur.problem.prescribed_values(cur.strain * thickness)
            w, H = cur.problem.fields(cur.a, pv_old)
            cur.a = new_problem.dofmap.restrict(w, H)
            cur.problem = new_problem
            cur.f_ext = None
            if seg.kind == "release":
                ev = new_problem.evaluate(
                    cur.a, new_problem.prescribed_values(), cur.state, 0.0, tangent=False
                )
                R0 = np.zeros(new_problem.n)
                top_z = new_problem.dofmap.free_index[cell.top_nodes(), 2]
                top_z = np.unique(top_z[top_z >= 0])
                R0[top_z] = ev.r[top_z]
                cur.f_ext = R0
        R0 = cur.f_ext
        cur.a_prev = None
        if duration <= 0:
            if seg.kind == "release":
                cur.f_ext = None
            continue

        # largest admissible fraction of the segment per step
        limits = [1.0]
        if eps_end != eps_start:
            limits.append(stepping.max_strain_increment / abs(eps_end - eps_start))
        if T_end != T_start:
            limits.append(stepping.max_temperature_increment_C / abs(T_end - T_start))
        if seg.kind == "release":
            limits.append(stepping.max_release_fraction)
        if seg.kind == "hold":
            limits.append(stepping.max_hold_fraction)
        ds_max = min(limits)
        ds = ds_max * stepping.first_step_fraction
        marks = _breakpoint_fractions(T_start, T_end, breakpoints_C)
        s = 0.0
        cutbacks = 0
        t0_seg = cur.t
        while s < 1.0 - 1e-12:
            ds_try = min(ds, 1.0 - s)
            nxt = [m for m in marks if m > s + 1e-12]
            if nxt and s + ds_try > nxt[0] + 1e-12:
                ds_try = nxt[0] - s
            s_new = s + ds_try
            t_new = t0_seg + s_new * duration
            T_new = T_start + s_new * (T_end - T_start)
            eps_new = eps_start + s_new * (eps_end - eps_start)
            dt = t_new - cur.t
            dt_r = reduced_time_increment(shift, cur.T, T_new, dt)
            prob = cur.problem
            pv = prob.prescribed_values(eps_new * thickness)
            f_ext = None if R0 is None else (1.0 - s_new) * R0
            a0 = cur.a
            if stepping.predictor == "secant" and cur.a_prev is not None and cur.dt_prev > 0:
                a0 = cur.a + (dt / cur.dt_prev) * (cur.a - cur.a_prev)
            res = newton(prob, a0, pv, cur.state, dt_r, f_ext, solver)
            if not res.converged and a0 is not cur.a:
                res = newton(prob, cur.a, pv, cur.state, dt_r, f_ext, solver)
            if not res.converged:
                cutbacks += 1
                log.info("step cut: %s at s=%.4f (%s)", seg.name, s_new, res.message)
                if cutbacks > stepping.max_cutbacks:
                    run.status = "failed"
                    run.message = (
                        f"segment {seg.name!r}: Newton failed {cutbacks} times in a row at "
                        f"t = {t_new:.6g} s, T = {T_new:.4g} degC, strain = {eps_new:.5g} "
                        f"({res.message}); the last converged state (t = {cur.t:.6g} s) is saved"
                    )
                    _finish(run, cur, step, wall0)
                    raise FESolveError(run.message, run)
                ds = ds_try * stepping.cut
                continue

            switched = False
            negative = res.negative_pivots
            if buckling.monitor:
                if negative is None:
                    negative = Factorization(
                        res.evaluation.K, solver.permc_spec, True
                    ).negative_pivots
                if (
                    negative is not None
                    and negative > cur.negative
                    and len(run.branch_switches) < buckling.max_switches
                ):
                    res, switched, negative = _try_switch(
                        run,
                        prob,
                        res,
                        pv,
                        cur,
                        dt_r,
                        f_ext,
                        buckling,
                        solver,
                        seg,
                        T_new,
                        eps_new,
                        negative,
                    )
            step += 1
            cur.a_prev, cur.dt_prev = (None, 0.0) if switched else (cur.a, dt)
            cur.a = res.a
            cur.state = res.evaluation.state
            cur.t, cur.T, cur.strain = t_new, T_new, eps_new
            cur.negative = negative if negative is not None else cur.negative
            cur.pressure, cur.theta = res.evaluation.pressure, res.evaluation.theta
            s = s_new
            _record(
                run,
                cur,
                step,
                seg.name,
                seg.control,
                res.iterations,
                res.residuals,
                cutbacks,
                dt,
                dt_r,
                negative,
                switched,
            )
            at_mark = any(abs(s - m) < 1e-9 for m in marks)
            if at_mark or s >= 1.0 - 1e-12 or (snapshot_every and step % snapshot_every == 0):
                label = seg.name if s >= 1.0 - 1e-12 else f"{seg.name}@{T_new:.4g}C"
                run.snapshots.append(_snapshot(cur, step, label))
            if progress is not None:
                progress(run.steps[-1])
            cutbacks = 0
            ds = (
                min(ds_try * stepping.grow, ds_max)
                if res.iterations <= stepping.fast_iterations
                else ds_try
            )
        if seg.kind == "release":
            cur.f_ext = None
    run.status = "completed"
    run.message = f"{step} steps"
    _finish(run, cur, step, wall0)
    return run


def _try_switch(run, prob, res, pv, cur, dt_r, f_ext, buckling, solver, seg, T, eps, negative):
    """Branch switching at a newly unstable equilibrium; returns (result, switched, negative)."""
    modes = unstable_modes(prob, res.evaluation.K, max(buckling.n_modes, negative + 1))
    in_plane = [m for m in modes if m.antisymmetry <= buckling.antisymmetry_max]
    entry = {
        "segment": seg.name,
        "time_s": cur.t,
        "temperature_C": T,
        "strain": eps,
        "negative_before": negative,
        "eigenvalues": [m.eigenvalue for m in modes],
        "antisymmetry": [m.antisymmetry for m in modes],
        "accepted": False,
    }
    if not in_plane:
        entry["note"] = "only through-thickness (spurious single-layer) modes: not followed"
        run.branch_switches.append(entry)
        return res, False, negative
    mode = in_plane[0]
    new = switch_branch(prob, res.a, pv, cur.state, dt_r, f_ext, mode, buckling, solver)
    if not new.converged:
        entry["note"] = f"re-convergence failed ({new.message}); stays on the symmetric branch"
        run.branch_switches.append(entry)
        return res, False, negative
    neg_new = Factorization(new.evaluation.K, solver.permc_spec, True).negative_pivots
    entry.update(negative_after=neg_new, iterations=new.iterations)
    if neg_new is not None and neg_new < negative:
        entry["accepted"] = True
        run.branch_switches.append(entry)
        log.info(
            "branch switch at %s, strain %.4f: %d -> %d negative", seg.name, eps, negative, neg_new
        )
        return new, True, neg_new
    entry["note"] = "perturbed solution is not more stable; stays on the symmetric branch"
    run.branch_switches.append(entry)
    return res, False, negative


def _breakpoint_fractions(T0, T1, breakpoints):
    if T1 == T0:
        return []
    out = []
    for Tb in breakpoints:
        f = (Tb - T0) / (T1 - T0)
        if 1e-9 < f < 1.0 - 1e-9:
            out.append(float(f))
    return sorted(out)


def _snapshot(cur: _Current, step: int, label: str) -> Snapshot:
    pv = cur.problem.prescribed_values(cur.strain * cur.problem.cell.geometry.thickness)
    return Snapshot(
        step=step,
        time_s=cur.t,
        temperature_C=cur.T,
        label=label,
        displacement=cur.problem.displacement(cur.a, pv),
        pressure=np.array(cur.pressure, copy=True),
        theta=np.array(cur.theta, copy=True),
    )


def _record(
    run, cur, step, segment, control, iterations, residuals, cutbacks, dt, dt_r, negative, switched
):
    cell = cur.problem.cell
    pv = cur.problem.prescribed_values(cur.strain * cell.geometry.thickness)
    u = cur.problem.displacement(cur.a, pv)
    top_uz = float(u[cell.top_nodes(), 2].mean())
    shapes = hole_shapes(cell, u)
    res = list(residuals)
    run.steps.append(
        {
            "step": step,
            "segment": segment,
            "control": control,
            "time_s": cur.t,
            "temperature_C": cur.T,
            "strain": cur.strain
            if cur.problem.dofmap.top_controlled
            else top_uz / cell.geometry.thickness,
            "dt_s": dt,
            "dt_reduced": dt_r,
            "newton_iterations": iterations,
            "residual_first": res[0] if res else float("nan"),
            "residual_last": res[-1] if res else float("nan"),
            "residuals": " ".join(f"{r:.3e}" for r in res),
            "cutbacks": cutbacks,
            "negative_eigenvalues": -1 if negative is None else int(negative),
            "branch_switch": bool(switched),
            "mean_aspect_ratio": (
                float(shapes["aspect_ratio"].mean()) if shapes["aspect_ratio"].size else np.nan
            ),
        }
    )
    for k in range(len(shapes["aspect_ratio"])):
        run.holes.append(
            {
                "step": step,
                "segment": segment,
                "time_s": cur.t,
                "temperature_C": cur.T,
                "hole": k,
                "aspect_ratio": float(shapes["aspect_ratio"][k]),
                "orientation_deg": float(shapes["orientation_deg"][k]),
                "area_ratio": float(shapes["area_ratio"][k]),
            }
        )


def _finish(run, cur, step, wall0):
    run.wall_time_s = time.perf_counter() - wall0
    pv = cur.problem.prescribed_values(cur.strain * cur.problem.cell.geometry.thickness)
    run.final_displacement = cur.problem.displacement(cur.a, pv)
    run.final_state = cur.state
    run.final_a = cur.a
    run.final_problem = cur.problem
    if not run.snapshots or run.snapshots[-1].step != step:
        run.snapshots.append(_snapshot(cur, step, "last converged"))
