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
as the strip driver: ``smpvisco.identification.shift.function.reduced_time_increment``, composite
6-point Gauss-Legendre on sub-intervals over which log10 a changes by at most 0.25.

Step control: each step's size is bounded by ``max_strain_increment``,
``max_temperature_increment_C``, ``max_release_fraction`` and ``max_hold_fraction``; it is
multiplied by ``grow`` after a step that needed at most ``fast_iterations`` Newton
iterations and by ``cut`` after a failed one; more than ``max_cutbacks`` consecutive cuts
abort the run with ``FESolveError`` carrying the run up to the last converged step (the
caller writes it). The Newton start is the secant extrapolation of the last two
converged steps of the same segment. Optional breakpoint temperatures are hit exactly
(Fig. 8's recovery snapshots). Stability monitoring and branch switching: ``buckling``.

Structure: ``MembraneStepper.steps()`` is a generator of ``StepResult`` (one per accepted
step: the converged ``Equilibrium``, Newton statistics, cut-backs, stability and
branch-switch records); ``RunRecorder`` (``smpvisco.fe.run_record``) consumes them into a
``MembraneRun`` (steps.csv and holes.csv rows, snapshots); ``run_membrane_protocol``
connects the two. Segment durations and end values come from
``smpvisco.mechanics.segments`` (shared with the strip).
"""

from __future__ import annotations

import logging
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace

import numpy as np

from smpvisco.core.options import options_from_mapping
from smpvisco.core.schema import schema_defaults
from smpvisco.fe.buckling import BranchStart, BucklingOptions, switch_branch, unstable_modes
from smpvisco.fe.newton import Factorization, SolverOptions, newton
from smpvisco.fe.problem import Problem
from smpvisco.fe.run_record import MembraneRun, RunRecorder
from smpvisco.identification.shift.function import reduced_time_increment
from smpvisco.mechanics.segments import SegmentTargets

log = logging.getLogger(__name__)


@dataclass(frozen=True)
@schema_defaults("membrane", "/$defs/membrane/properties/stepping")
class SteppingOptions:
    """Load stepping of the membrane's FE solve: the largest strain, temperature and
    release/hold increments, the first step, growth and cutback of the step, and the
    Newton predictor. (The strip integrator's time steps are
    ``smpvisco.mechanics.uniaxial.StepControl``, another solver's options.)"""

    max_strain_increment: float
    max_temperature_increment_C: float
    max_release_fraction: float
    max_hold_fraction: float
    first_step_fraction: float
    grow: float
    cut: float
    max_cutbacks: int
    fast_iterations: int
    predictor: str

    @classmethod
    def from_dict(cls, d: dict | None) -> SteppingOptions:
        return options_from_mapping(cls, d, "stepping options")


@dataclass(frozen=True)
class MembraneSolveOptions:
    """How a membrane protocol is solved: the load stepping, Newton's options, the buckling
    monitor, and the temperatures (degC) a step must land on (``breakpoints_C``, e.g. the
    recovery snapshots). None takes the defaults of the schema."""

    stepping: SteppingOptions | None = None
    solver: SolverOptions | None = None
    buckling: BucklingOptions | None = None
    breakpoints_C: Sequence[float] = ()


class FESolveError(RuntimeError):
    def __init__(self, message: str, run: MembraneRun):
        super().__init__(message)
        self.run = run


class SteppingError(RuntimeError):
    """Raised by ``MembraneStepper.steps`` when the protocol cannot be continued.

    ``newton_failed`` tells a run of failed step cuts (the last converged state is worth
    saving) from a protocol the membrane cannot follow (nothing to save).
    """

    def __init__(self, message: str, *, newton_failed: bool):
        super().__init__(message)
        self.newton_failed = newton_failed


@dataclass(frozen=True)
class Equilibrium:
    """A converged state of the membrane."""

    problem: Problem
    a: np.ndarray  # reduced unknowns of ``problem``
    internal: object  # material state at the quadrature points
    time_s: float
    temperature_C: float
    strain: float  # prescribed thickness strain (the last one while the top is free)
    pressure: np.ndarray
    theta: np.ndarray

    def displacement(self) -> np.ndarray:
        pv = self.problem.prescribed_values(self.strain * self.problem.cell.geometry.thickness)
        return self.problem.displacement(self.a, pv)


@dataclass(frozen=True)
class StepResult:
    """One accepted step (step 0: the initial state) as ``MembraneStepper.steps`` yields it.

    ``snapshot`` is the label of a state the protocol asks to keep (the initial state, a
    segment end, a breakpoint temperature), else None; ``switch_attempts`` the
    branch-switching records made at this step (``MembraneRun.branch_switches``).
    """

    step: int
    segment: str
    control: str
    equilibrium: Equilibrium
    dt_s: float = 0.0
    dt_reduced: float = 0.0
    newton_iterations: int = 0
    residuals: tuple = ()
    cutbacks: int = 0
    negative_eigenvalues: int | None = None
    branch_switch: bool = False
    switch_attempts: tuple = ()
    snapshot: str | None = None


@dataclass(frozen=True)
class _Trial:
    """A step tried from the current equilibrium to segment fraction ``fraction``."""

    fraction: float
    time_s: float
    temperature_C: float
    strain: float
    dt: float
    dt_reduced: float
    prescribed: np.ndarray
    f_ext: np.ndarray | None


class MembraneStepper:
    """Adaptive stepping of ``problem`` through ``protocol``: ``steps()`` yields a
    ``StepResult`` per accepted step and keeps ``current`` (the last converged state)
    and ``step`` (its number) up to date, also when it raises ``SteppingError``.

    Parameters
    ----------
    problem
        The membrane built with a prescribed top (strain control); force-controlled
        segments switch to the traction-free top automatically.
    protocol
        A ``smpvisco.mechanics.protocols.Protocol``.
    shift
        ``ShiftFunction`` of the reduced time (None: a(T) = 1).
    options : MembraneSolveOptions, optional
        Step control, Newton and stability options (defaults when None) and the
        temperatures every temperature ramp hits exactly.
    """

    def __init__(
        self, problem: Problem, protocol, shift=None, options: MembraneSolveOptions | None = None
    ):
        options = options or MembraneSolveOptions()
        self.protocol = protocol
        self.shift = shift
        self.stepping = options.stepping or SteppingOptions()
        self.solver = options.solver or SolverOptions()
        self.buckling = options.buckling or BucklingOptions()
        self.breakpoints_C = options.breakpoints_C
        self.thickness = problem.cell.geometry.thickness
        self._problems = {"prescribed": problem}
        n_elements = problem.cell.n_elements
        self.current = Equilibrium(
            problem=problem,
            a=np.zeros(problem.n),
            internal=problem.constitutive.initial_state((n_elements, problem.disc.n_quad)),
            time_s=0.0,
            temperature_C=float(protocol.initial_temperature_C),
            strain=0.0,
            pressure=np.zeros(n_elements),
            theta=np.ones(n_elements),
        )
        self.step = 0
        self._f_ext = None  # reactions a release starts from
        self._a_prev = None  # secant predictor: previous converged unknowns and step
        self._dt_prev = 0.0
        self._negative = 0  # negative tangent eigenvalues of the current equilibrium
        self._switch_attempts = 0

    def steps(self) -> Iterator[StepResult]:
        """The initial state, then every accepted step of every segment."""
        cur = self.current
        yield StepResult(
            step=0, segment="initial", control="strain", equilibrium=cur, snapshot="initial"
        )
        for seg in self.protocol.segments:
            yield from self._segment_steps(seg)

    def _segment_steps(self, seg) -> Iterator[StepResult]:
        cur = self.current
        targets = SegmentTargets.of(seg, temperature_C=cur.temperature_C, strain=cur.strain)
        self._enter(seg)
        load = self._f_ext
        self._a_prev = None
        if targets.duration_s > 0:
            yield from self._advance(seg, targets, load)
        if seg.kind == "release":
            self._f_ext = None

    def _enter(self, seg) -> None:
        """Switch to the top-face condition of ``seg`` (and, for a release, take the top
        reactions it ramps to zero)."""
        cur = self.current
        top = "prescribed" if seg.control == "strain" else "free"
        if top == "prescribed" and not cur.problem.dofmap.top_controlled:
            raise SteppingError(
                f"segment {seg.name!r}: strain control after the top face was released is "
                "not supported (the free top face is not flat)",
                newton_failed=False,
            )
        if top not in self._problems:
            self._problems[top] = self._problems["prescribed"].with_top(top)
        new_problem = self._problems[top]
        if new_problem is cur.problem:
            return
        w, H = cur.problem.fields(cur.a, cur.problem.prescribed_values(cur.strain * self.thickness))
        self.current = cur = replace(cur, problem=new_problem, a=new_problem.dofmap.restrict(w, H))
        self._f_ext = None
        if seg.kind == "release":
            ev = new_problem.evaluate(
                cur.a, new_problem.prescribed_values(), cur.internal, 0.0, tangent=False
            )
            R0 = np.zeros(new_problem.n)
            top_z = new_problem.dofmap.free_index[new_problem.cell.top_nodes(), 2]
            top_z = np.unique(top_z[top_z >= 0])
            R0[top_z] = ev.r[top_z]
            self._f_ext = R0

    def _largest_fraction(self, seg, targets: SegmentTargets) -> float:
        """Largest admissible fraction of the segment per step."""
        opts = self.stepping
        limits = [1.0]
        if targets.strain_end != targets.strain_start:
            limits.append(opts.max_strain_increment / abs(targets.strain_change))
        if targets.temperature_end_C != targets.temperature_start_C:
            limits.append(opts.max_temperature_increment_C / abs(targets.temperature_change_C))
        if seg.kind == "release":
            limits.append(opts.max_release_fraction)
        if seg.kind == "hold":
            limits.append(opts.max_hold_fraction)
        return min(limits)

    def _advance(self, seg, targets: SegmentTargets, load) -> Iterator[StepResult]:
        """Steps from fraction 0 to 1 of ``seg``: cut on failure, grow when fast."""
        opts = self.stepping
        ds_max = self._largest_fraction(seg, targets)
        ds = ds_max * opts.first_step_fraction
        marks = _breakpoint_fractions(
            targets.temperature_start_C, targets.temperature_end_C, self.breakpoints_C
        )
        s, cutbacks, t0_seg = 0.0, 0, self.current.time_s
        while s < 1.0 - 1e-12:
            ds_try = min(ds, 1.0 - s)
            nxt = [m for m in marks if m > s + 1e-12]
            if nxt and s + ds_try > nxt[0] + 1e-12:
                ds_try = nxt[0] - s
            trial = self._trial(targets, t0_seg, s + ds_try, load)
            res = self._solve(trial)
            if not res.converged:
                cutbacks += 1
                self._check_cutbacks(seg, trial, res, cutbacks)
                ds = ds_try * opts.cut
                continue
            s = trial.fraction
            at_mark = any(abs(s - m) < 1e-9 for m in marks)
            result = self._accept(seg, trial, res, cutbacks)
            if s >= 1.0 - 1e-12:
                result = replace(result, snapshot=seg.name)
            elif at_mark:
                result = replace(result, snapshot=f"{seg.name}@{trial.temperature_C:.4g}C")
            yield result
            cutbacks = 0
            fast = res.iterations <= opts.fast_iterations
            ds = min(ds_try * opts.grow, ds_max) if fast else ds_try

    def _trial(self, targets: SegmentTargets, t0_seg: float, s_new: float, load) -> _Trial:
        cur = self.current
        t_new = t0_seg + s_new * targets.duration_s
        T_new = targets.temperature_at(s_new)
        eps_new = targets.strain_at(s_new)
        dt = t_new - cur.time_s
        return _Trial(
            fraction=s_new,
            time_s=t_new,
            temperature_C=T_new,
            strain=eps_new,
            dt=dt,
            dt_reduced=reduced_time_increment(self.shift, cur.temperature_C, T_new, dt),
            prescribed=cur.problem.prescribed_values(eps_new * self.thickness),
            f_ext=None if load is None else targets.remaining_load_fraction(s_new) * load,
        )

    def _solve(self, trial: _Trial):
        """Newton from the secant predictor, retried from the last state if that fails."""
        cur = self.current
        a0 = cur.a
        if self.stepping.predictor == "secant" and self._a_prev is not None and self._dt_prev > 0:
            a0 = cur.a + (trial.dt / self._dt_prev) * (cur.a - self._a_prev)
        args = (trial.prescribed, cur.internal, trial.dt_reduced)
        options = {"f_ext": trial.f_ext, "options": self.solver, "lazy_tangent": True}
        res = newton(cur.problem, a0, *args, **options)
        if not res.converged and a0 is not cur.a:
            res = newton(cur.problem, cur.a, *args, **options)
        return res

    def _check_cutbacks(self, seg, trial: _Trial, res, cutbacks: int) -> None:
        log.info("step cut: %s at s=%.4f (%s)", seg.name, trial.fraction, res.message)
        if cutbacks > self.stepping.max_cutbacks:
            raise SteppingError(
                f"segment {seg.name!r}: Newton failed {cutbacks} times in a row at "
                f"t = {trial.time_s:.6g} s, T = {trial.temperature_C:.4g} degC, strain = "
                f"{trial.strain:.5g} ({res.message}); the last converged state "
                f"(t = {self.current.time_s:.6g} s) is saved",
                newton_failed=True,
            )

    def _accept(self, seg, trial: _Trial, res, cutbacks: int) -> StepResult:
        """Stability check (and branch switch) of a converged step, then make it current."""
        res, switched, negative, attempts = self._stabilise(seg, trial, res)
        cur = self.current
        self.step += 1
        self._a_prev, self._dt_prev = (None, 0.0) if switched else (cur.a, trial.dt)
        ev = res.evaluation
        self.current = replace(
            cur,
            a=res.a,
            internal=ev.state,
            time_s=trial.time_s,
            temperature_C=trial.temperature_C,
            strain=trial.strain,
            pressure=ev.pressure,
            theta=ev.theta,
        )
        self._negative = negative if negative is not None else self._negative
        return StepResult(
            step=self.step,
            segment=seg.name,
            control=seg.control,
            equilibrium=self.current,
            dt_s=trial.dt,
            dt_reduced=trial.dt_reduced,
            newton_iterations=res.iterations,
            residuals=tuple(res.residuals),
            cutbacks=cutbacks,
            negative_eigenvalues=negative,
            branch_switch=switched,
            switch_attempts=attempts,
        )

    def _stabilise(self, seg, trial: _Trial, res):
        """(result, switched, negative eigenvalues, switch records) of a converged step."""
        negative = res.negative_pivots
        if not self.buckling.monitor:
            return res, False, negative, ()
        if negative is None:
            K = res.tangent()
            negative = Factorization(K, self.solver.permc_spec, True).negative_pivots
        if (
            negative is None
            or negative <= self._negative
            or self._switch_attempts >= self.buckling.max_switches
        ):
            return res, False, negative, ()
        self._switch_attempts += 1
        res, switched, negative, entry = self._try_switch(seg, trial, res, negative)
        return res, switched, negative, (entry,)

    def _try_switch(self, seg, trial: _Trial, res, negative: int):
        """Branch switching at a newly unstable equilibrium; returns (result, switched,
        negative, record)."""
        prob, opts = self.current.problem, self.buckling
        modes = unstable_modes(prob, res.tangent(), max(opts.n_modes, negative + 1))
        in_plane = [m for m in modes if m.antisymmetry <= opts.antisymmetry_max]
        entry = {
            "segment": seg.name,
            "time_s": self.current.time_s,
            "temperature_C": trial.temperature_C,
            "strain": trial.strain,
            "negative_before": negative,
            "eigenvalues": [m.eigenvalue for m in modes],
            "antisymmetry": [m.antisymmetry for m in modes],
            "accepted": False,
        }
        if not in_plane:
            entry["note"] = "only through-thickness (spurious single-layer) modes: not followed"
            return res, False, negative, entry
        start = BranchStart(
            a=res.a,
            prescribed=trial.prescribed,
            state_n=self.current.internal,
            dt_reduced=trial.dt_reduced,
            f_ext=trial.f_ext,
        )
        new = switch_branch(prob, start, in_plane[0], opts, self.solver)
        if not new.converged:
            entry["note"] = f"re-convergence failed ({new.message}); stays on the symmetric branch"
            return res, False, negative, entry
        neg_new = Factorization(new.evaluation.K, self.solver.permc_spec, True).negative_pivots
        entry.update(negative_after=neg_new, iterations=new.iterations)
        if neg_new is not None and neg_new < negative:
            entry["accepted"] = True
            log.info(
                "branch switch at %s, strain %.4f: %d -> %d negative",
                seg.name,
                trial.strain,
                negative,
                neg_new,
            )
            return new, True, neg_new, entry
        entry["note"] = "perturbed solution is not more stable; stays on the symmetric branch"
        return res, False, negative, entry


def _breakpoint_fractions(T0, T1, breakpoints):
    if T1 == T0:
        return []
    out = []
    for Tb in breakpoints:
        f = (Tb - T0) / (T1 - T0)
        if 1e-9 < f < 1.0 - 1e-9:
            out.append(float(f))
    return sorted(out)


def run_membrane_protocol(
    problem: Problem,
    protocol,
    shift=None,
    options: MembraneSolveOptions | None = None,
    *,
    snapshot_every: int = 0,
    progress=None,
) -> MembraneRun:
    """Run ``protocol`` (a smpvisco.mechanics.protocols.Protocol) on the membrane ``problem``.

    ``MembraneStepper`` produces the steps, ``RunRecorder`` writes them into the run.

    Parameters
    ----------
    problem, protocol, shift, options
        As for ``MembraneStepper``.
    snapshot_every, progress
        As for ``RunRecorder``.

    Returns
    -------
    MembraneRun
        Status "completed". A run that cannot be continued raises ``FESolveError``
        carrying the run (status "failed" and the last converged state when Newton failed).
    """
    recorder = RunRecorder(problem, snapshot_every=snapshot_every, progress=progress)
    stepper = MembraneStepper(problem, protocol, shift, options)
    try:
        for result in stepper.steps():
            recorder.record(result)
    except SteppingError as exc:
        if exc.newton_failed:
            recorder.finish(stepper.current, stepper.step, status="failed", message=str(exc))
        raise FESolveError(str(exc), recorder.run) from None
    return recorder.finish(
        stepper.current, stepper.step, status="completed", message=f"{stepper.step} steps"
    )
