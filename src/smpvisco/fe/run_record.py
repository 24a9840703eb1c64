"""The record of a membrane run: per-step and per-hole rows, snapshots, the final state.

``RunRecorder`` consumes the ``StepResult`` of each accepted step of
``smpvisco.fe.stepping.MembraneStepper`` into a ``MembraneRun``: the ``steps.csv`` row
(time, temperature, strain, Newton statistics, cut-backs, stability, mean hole aspect
ratio), the ``holes.csv`` rows (aspect ratio, orientation and area ratio of every hole at
mid-thickness), the snapshots the protocol or ``snapshot_every`` asks for, and the
branch-switch records; ``finish`` closes it at the last converged state.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from smpvisco.fe.holes import hole_shapes
from smpvisco.fe.problem import Problem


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


class RunRecorder:
    """Consumer of ``StepResult``: writes the per-step and per-hole rows, the snapshots and
    the branch-switch records of a ``MembraneRun``.

    Parameters
    ----------
    problem
        The problem the run was started with (``MembraneRun.problem``).
    snapshot_every
        Also keep every n-th step (0: only the states the protocol asks for).
    progress
        Called with each step's row after it is recorded (not for the initial state).
    """

    def __init__(self, problem: Problem, *, snapshot_every: int = 0, progress=None):
        self.run = MembraneRun(problem=problem)
        self.snapshot_every = snapshot_every
        self.progress = progress
        self._wall0 = time.perf_counter()

    def record(self, result) -> None:
        """Add the rows, snapshot and branch-switch records of one step (``StepResult``)."""
        run = self.run
        run.branch_switches.extend(result.switch_attempts)
        u = result.equilibrium.displacement()
        shapes = hole_shapes(result.equilibrium.problem.cell, u)
        run.steps.append(step_row(result, u, shapes))
        run.holes.extend(hole_rows(result, shapes))
        label = result.snapshot
        every = self.snapshot_every
        if label is None and every and result.step % every == 0:
            label = f"{result.segment}@{result.equilibrium.temperature_C:.4g}C"
        if label is not None:
            run.snapshots.append(_snapshot(result.equilibrium, result.step, label))
        if self.progress is not None and result.step > 0:
            self.progress(run.steps[-1])

    def finish(self, current, step: int, *, status: str, message: str) -> MembraneRun:
        """Close the run at ``current`` (the last converged ``Equilibrium``, step ``step``)."""
        run = self.run
        run.status, run.message = status, message
        run.wall_time_s = time.perf_counter() - self._wall0
        run.final_displacement = current.displacement()
        run.final_state = current.internal
        run.final_a = current.a
        run.final_problem = current.problem
        if not run.snapshots or run.snapshots[-1].step != step:
            run.snapshots.append(_snapshot(current, step, "last converged"))
        return run


def step_row(result, u: np.ndarray, shapes: dict) -> dict:
    """The ``steps.csv`` row of a step; ``u`` its total nodal displacement, ``shapes``
    its ``hole_shapes``."""
    eq = result.equilibrium
    cell = eq.problem.cell
    res = list(result.residuals)
    if eq.problem.dofmap.top_controlled:
        strain = eq.strain
    else:
        strain = float(u[cell.top_nodes(), 2].mean()) / cell.geometry.thickness
    negative = result.negative_eigenvalues
    return {
        "step": result.step,
        "segment": result.segment,
        "control": result.control,
        "time_s": eq.time_s,
        "temperature_C": eq.temperature_C,
        "strain": strain,
        "dt_s": result.dt_s,
        "dt_reduced": result.dt_reduced,
        "newton_iterations": result.newton_iterations,
        "residual_first": res[0] if res else float("nan"),
        "residual_last": res[-1] if res else float("nan"),
        "residuals": " ".join(f"{r:.3e}" for r in res),
        "cutbacks": result.cutbacks,
        "negative_eigenvalues": -1 if negative is None else int(negative),
        "branch_switch": bool(result.branch_switch),
        "mean_aspect_ratio": (
            float(shapes["aspect_ratio"].mean()) if shapes["aspect_ratio"].size else np.nan
        ),
    }


def hole_rows(result, shapes: dict) -> list[dict]:
    """The ``holes.csv`` rows of a step, one per hole (``shapes``: its ``hole_shapes``)."""
    eq = result.equilibrium
    return [
        {
            "step": result.step,
            "segment": result.segment,
            "time_s": eq.time_s,
            "temperature_C": eq.temperature_C,
            "hole": k,
            "aspect_ratio": float(shapes["aspect_ratio"][k]),
            "orientation_deg": float(shapes["orientation_deg"][k]),
            "area_ratio": float(shapes["area_ratio"][k]),
        }
        for k in range(len(shapes["aspect_ratio"]))
    ]


def _snapshot(eq, step: int, label: str) -> Snapshot:
    return Snapshot(
        step=step,
        time_s=eq.time_s,
        temperature_C=eq.temperature_C,
        label=label,
        displacement=eq.displacement(),
        pressure=np.array(eq.pressure, copy=True),
        theta=np.array(eq.theta, copy=True),
    )
