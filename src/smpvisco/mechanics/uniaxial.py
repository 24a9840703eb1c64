"""Homogeneous strip under uniaxial stress driven through a thermo-mechanical protocol.

Kinematics: F = diag(lambda, mu, mu); engineering axial strain eps = lambda - 1. The
lateral faces are traction-free, P_22 = P_33 = 0 (solved for mu by Newton with the
material's consistent tangent, dP_22/dmu = A_2222 + A_2233). Strain control prescribes
lambda; force control prescribes the axial nominal stress P_11 (zero, or a linear ramp to
zero for unloading) and solves for (lambda, mu) together.

Stresses reported: ``stress_MPa`` = engineering (nominal) axial stress P_11 = force /
undeformed cross-section; ``cauchy_stress_MPa`` = true axial stress sigma_11 = P_11 lambda / J.

Temperature enters only through the reduced time (the model has no thermal expansion):
over a step of length dt in which T varies linearly,

    dt_reduced = integral_{t_n}^{t_n+1} dt / a(T(t)),

evaluated by composite Gauss-Legendre quadrature with sub-intervals no wider than
``max_log10a_per_subinterval`` decades of a(T), so it is exact to round-off even when a(T)
changes by decades within one step.

Step control (all sizes multiplied by ``step_factor``; halving it halves every step):
the step is the smallest of a geometric sequence restarted at each segment (``first_step_s``
growing by 1 + (growth - 1) step_factor per step, so that dt/t after a change of loading
also halves with step_factor, to resolve the transients after a change of loading), the
bound ``max_time_step_s``, the temperature bound ``max_temperature_step_C`` and the
prescribed-strain bound ``max_strain_step``. In force control the strain change is only
known after the step, so a step whose strain change exceeds ``max_strain_step`` is rejected
and retried at half the size.

Segment duration, end temperature and end strain come from
``smpvisco.mechanics.segments`` (shared with the FE membrane).

Snapshots at the end of each segment hold the branch non-equilibrium stresses
(sigma_i,11 - sigma_i,22, the additive contribution of branch i to the axial Cauchy stress
under uniaxial stress), for the paper's Fig. 4b.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from smpvisco.core.options import options_from_mapping
from smpvisco.core.schema import schema_defaults
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.shift.function import reduced_time_increment as shift_reduced_time
from smpvisco.mechanics.material import PointEvaluator, ViscoelasticMaterial, initial_state
from smpvisco.mechanics.protocols import Protocol, Segment
from smpvisco.mechanics.segments import SegmentTargets

# Newton on the stretches: the evaluation is accepted when the proposed correction is below
# _STRETCH_TOL (relative stretch), so the force residual left is ~ stiffness x 1e-13 (1e-10 MPa
# for a glassy kappa ~ 1e3 MPa); below _STAGNATION_TOL a correction that no longer shrinks
# means round-off has been reached, and the evaluation is accepted as well.
_STRETCH_TOL = 1e-13
_STAGNATION_TOL = 1e-10
_MAX_NEWTON = 30


@dataclass(frozen=True)
@schema_defaults("step_control", "/$defs/step_control")
class StepControl:
    """Time steps of the strip integrator: a factor on every step limit, the first step and
    its growth, the largest time, temperature and strain steps, and the Gauss points of the
    reduced-time integral. (The membrane's load stepping is
    ``smpvisco.fe.stepping.SteppingOptions``, another solver's options.)"""

    step_factor: float
    first_step_s: float
    growth: float
    max_time_step_s: float
    max_temperature_step_C: float
    max_strain_step: float
    gauss_points: int
    max_log10a_per_subinterval: float

    def __post_init__(self):
        for name in (
            "step_factor",
            "first_step_s",
            "max_time_step_s",
            "max_temperature_step_C",
            "max_strain_step",
            "max_log10a_per_subinterval",
        ):
            if not getattr(self, name) > 0:
                raise ValueError(f"StepControl.{name} must be > 0")
        if not self.growth >= 1.0:
            raise ValueError("StepControl.growth must be >= 1")
        if int(self.gauss_points) < 1:
            raise ValueError("StepControl.gauss_points must be >= 1")

    @classmethod
    def from_dict(cls, d: dict | None) -> StepControl:
        return options_from_mapping(cls, d, "step-control keys")


@dataclass
class StripState:
    """Everything the strip carries from one step to the next."""

    time_s: float
    temperature_C: float
    stretch: float
    lateral: float
    cv_inv: np.ndarray
    stress: float = 0.0
    cauchy: float = 0.0
    branch_axial: np.ndarray | None = None


@dataclass(frozen=True)
class UniaxialResult:
    frame: pd.DataFrame
    snapshots: dict = field(default_factory=dict)
    n_steps: int = 0
    n_evaluations: int = 0
    n_rejected: int = 0
    wall_time_s: float = 0.0


def reduced_time_increment(shift: ShiftFunction, T0, T1, dt, control: StepControl = None):
    """:func:`smpvisco.identification.shift.function.reduced_time_increment` with the step control's
    quadrature."""
    control = control or StepControl()
    return shift_reduced_time(
        shift, T0, T1, dt, int(control.gauss_points), control.max_log10a_per_subinterval
    )


def _evaluate_strip(point, lam, mu, cv_inv, dt_r):
    F = np.diag([lam, mu, mu])
    return point(F, cv_inv, dt_r)


def _solve_strain_control(point, lam, mu_guess, cv_inv, dt_r):
    """mu such that P_22 = 0 at prescribed lambda; returns (response, mu, evaluations).
    ``point``: the material's ``PointEvaluator``."""
    mu = mu_guess
    previous = np.inf
    for it in range(1, _MAX_NEWTON + 1):
        r = _evaluate_strip(point, lam, mu, cv_inv, dt_r)
        slope = r.A[1, 1, 1, 1] + r.A[1, 1, 2, 2]
        delta = -r.P[1, 1] / slope
        size = abs(delta) / mu
        if size <= _STRETCH_TOL or (size <= _STAGNATION_TOL and size >= previous):
            return r, mu, it
        previous = size
        mu = mu + np.clip(delta, -0.2 * mu, 0.2 * mu)
    raise RuntimeError(
        f"lateral equilibrium not found in {_MAX_NEWTON} Newton iterations "
        f"(lambda = {lam:.6g}, last P_22 = {r.P[1, 1]:.3e} MPa)"
    )


def _solve_force_control(point, target, lam_guess, mu_guess, cv_inv, dt_r):
    """(lambda, mu) such that P_11 = target and P_22 = 0 (``point``: a PointEvaluator)."""
    lam, mu = lam_guess, mu_guess
    previous = np.inf
    for it in range(1, _MAX_NEWTON + 1):
        r = _evaluate_strip(point, lam, mu, cv_inv, dt_r)
        A = r.A
        jac = np.array(
            [
                [A[0, 0, 0, 0], A[0, 0, 1, 1] + A[0, 0, 2, 2]],
                [A[1, 1, 0, 0], A[1, 1, 1, 1] + A[1, 1, 2, 2]],
            ]
        )
        res = np.array([r.P[0, 0] - target, r.P[1, 1]])
        delta = -np.linalg.solve(jac, res)
        size = max(abs(delta[0]) / lam, abs(delta[1]) / mu)
        if size <= _STRETCH_TOL or (size <= _STAGNATION_TOL and size >= previous):
            return r, lam, mu, it
        previous = size
        scale = min(1.0, 0.2 / size)
        lam, mu = lam + scale * delta[0], mu + scale * delta[1]
    raise RuntimeError(
        f"uniaxial force equilibrium not found in {_MAX_NEWTON} Newton iterations "
        f"(target P_11 = {target:.3e} MPa, last residual {res})"
    )


def _predict(history, t, lam, mu):
    """Start of the Newton iteration: quadratic extrapolation of the stretches through the
    last three steps of the segment (linear through two), so the first correction is small
    and Newton usually stops after two evaluations."""
    if len(history) < 2:
        return lam, mu
    ts = np.array([h[0] for h in history])
    out = []
    for k in (1, 2):
        ys = np.array([h[k] for h in history])
        # Lagrange form through the points; weights sum to one
        w = np.ones(len(ts))
        for i in range(len(ts)):
            for j in range(len(ts)):
                if i != j:
                    w[i] *= (t - ts[j]) / (ts[i] - ts[j])
        out.append(float(w @ ys))
    return out[0], out[1]


@dataclass
class _StripRun:
    """What the segments of one strip run share."""

    mat: ViscoelasticMaterial
    shift: ShiftFunction
    ctl: StepControl
    rows: list
    counters: dict
    point: PointEvaluator | None = None

    def __post_init__(self):
        if self.point is None:
            self.point = PointEvaluator(self.mat)


@dataclass
class _SegmentCursor:
    """Step control within one segment."""

    elapsed: float
    geometric: float  # next step of the geometric sequence
    # (time in segment, lam, mu) of the segment start and its last accepted steps; the
    # previous segment is left out: its loading rate is not this one's
    history: list
    strain_rate: float = 0.0  # |d eps / dt| of the last accepted step (force control)
    stepped: bool = False


@dataclass(frozen=True)
class _Step:
    """A converged step: material response, stretches, length and end temperature."""

    response: object
    lam: float
    mu: float
    dt: float
    temperature_C: float


def _run_segment(run: _StripRun, seg: Segment, st: StripState) -> None:
    targets = SegmentTargets.of(seg, temperature_C=st.temperature_C, strain=st.stretch - 1.0)
    duration, t0 = targets.duration_s, st.time_s
    cursor = _SegmentCursor(
        elapsed=0.0,
        geometric=run.ctl.first_step_s * run.ctl.step_factor,
        history=[(0.0, st.stretch, st.lateral)],
    )
    load = st.stress
    # A zero-length segment still gets one (elastic) step so that jumps are applied.
    while cursor.elapsed < duration or (duration == 0 and not cursor.stepped):
        dt = _step_size(run.ctl, targets, cursor)
        step = _solve_step(run, seg, st, targets, cursor, dt=dt, load=load)
        _accept(run, seg, st, cursor, step, duration=duration, t0=t0)
        if duration == 0:
            break
    st.time_s = t0 + duration


def _step_size(ctl: StepControl, targets: SegmentTargets, cursor: _SegmentCursor) -> float:
    """The next time step: the smallest bound, stretched to the segment end if only a sliver
    would be left."""
    f = ctl.step_factor
    duration = targets.duration_s
    dT_dt = abs(targets.temperature_change_C) / duration if duration > 0 else 0.0
    deps_dt = abs(targets.strain_change) / duration if duration > 0 else 0.0
    bounds = [cursor.geometric, ctl.max_time_step_s * f]
    if dT_dt > 0:
        bounds.append(ctl.max_temperature_step_C * f / dT_dt)
    if deps_dt > 0:
        bounds.append(ctl.max_strain_step * f / deps_dt)
    if cursor.strain_rate > 0:
        # in force control the strain rate is only known from the last step; aim a little
        # below the bound so that few steps are rejected
        bounds.append(0.8 * ctl.max_strain_step * f / cursor.strain_rate)
    dt = min(bounds)
    remaining = duration - cursor.elapsed
    if dt >= remaining or remaining - dt < 0.25 * dt:
        dt = remaining
    return dt


def _solve_step(run, seg, st, targets, cursor, *, dt: float, load: float) -> _Step:
    """Equilibrium at the end of a step of length ``dt`` (or of a shorter one: force control
    halves a step that fails or changes the strain by more than ``max_strain_step``)."""
    ctl, duration = run.ctl, targets.duration_s
    while True:
        s1 = (cursor.elapsed + dt) / duration if duration > 0 else 1.0
        s0 = cursor.elapsed / duration if duration > 0 else 0.0
        T0, T1 = targets.temperature_at(s0), targets.temperature_at(s1)
        dt_r = reduced_time_increment(run.shift, T0, T1, dt, ctl)
        lam_g, mu_g = _predict(cursor.history, cursor.elapsed + dt, st.stretch, st.lateral)
        if seg.control != "force":
            lam = targets.stretch_at(s1)
            if not cursor.stepped:
                # lateral guess from incompressibility keeps the first Newton short
                mu_g = st.lateral * np.sqrt(st.stretch / lam)
            r, mu, it = _solve_strain_control(run.point, lam, mu_g, st.cv_inv, dt_r)
            run.counters["evaluations"] += it
            return _Step(r, lam, mu, dt, T1)
        target = load * targets.remaining_load_fraction(s1) if seg.kind == "release" else 0.0
        try:
            r, lam, mu, it = _solve_force_control(run.point, target, lam_g, mu_g, st.cv_inv, dt_r)
        except (RuntimeError, np.linalg.LinAlgError, ValueError):
            if dt > 1e-8:
                dt *= 0.5
                continue
            raise
        run.counters["evaluations"] += it
        if abs(lam - st.stretch) > ctl.max_strain_step * ctl.step_factor and dt > 1e-6:
            run.counters["rejected"] += 1
            dt *= 0.5
            cursor.geometric = dt
            continue
        cursor.strain_rate = abs(lam - st.stretch) / dt if dt > 0 else 0.0
        return _Step(r, lam, mu, dt, T1)


def _accept(run, seg, st, cursor, step: _Step, *, duration: float, t0: float) -> None:
    """Make ``step`` the strip's state and append its row."""
    lam, mu, dt, r = step.lam, step.mu, step.dt, step.response
    cursor.stepped = True
    cursor.history = (cursor.history + [(cursor.elapsed + dt, lam, mu)])[-3:]
    cursor.elapsed = duration if dt == duration - cursor.elapsed else cursor.elapsed + dt
    cursor.geometric = dt * (1.0 + (run.ctl.growth - 1.0) * run.ctl.step_factor)
    J = lam * mu * mu
    st.time_s = t0 + cursor.elapsed
    st.temperature_C = step.temperature_C
    st.stretch, st.lateral = lam, mu
    st.cv_inv = r.state
    st.stress = float(r.P[0, 0])
    st.cauchy = float(r.kirchhoff[0, 0] / J)
    st.branch_axial = (r.branch_kirchhoff[:, 0, 0] - r.branch_kirchhoff[:, 1, 1]) / J
    run.counters["steps"] += 1
    run.rows.append(
        (st.time_s, st.temperature_C, lam - 1.0, st.stress, st.cauchy, mu, seg.name, seg.kind)
    )


_COLUMNS = [
    "time_s",
    "temperature_C",
    "strain",
    "stress_MPa",
    "cauchy_stress_MPa",
    "lateral_stretch",
    "segment",
    "segment_kind",
]


def run_protocol(
    mat: ViscoelasticMaterial,
    shift: ShiftFunction,
    protocol: Protocol,
    control: StepControl | None = None,
) -> UniaxialResult:
    """Run a protocol on the strip; one row per time step (plus the initial state)."""
    ctl = control or StepControl()
    start = time.perf_counter()
    st = StripState(
        time_s=0.0,
        temperature_C=float(protocol.initial_temperature_C),
        stretch=1.0,
        lateral=1.0,
        cv_inv=initial_state(mat, ()),
        branch_axial=np.zeros(mat.n_branches),
    )
    rows = [(0.0, st.temperature_C, 0.0, 0.0, 0.0, 1.0, "initial", "initial")]
    counters = {"steps": 0, "evaluations": 0, "rejected": 0}
    snapshots = {}
    strip = _StripRun(mat, shift, ctl, rows, counters)
    for seg in protocol.segments:
        _run_segment(strip, seg, st)
        snapshots[seg.name] = {
            "time_s": st.time_s,
            "temperature_C": st.temperature_C,
            "strain": st.stretch - 1.0,
            "stress_MPa": st.stress,
            "cauchy_stress_MPa": st.cauchy,
            "tau_s": np.asarray(mat.tau).copy(),
            "branch_axial_stress_MPa": np.asarray(st.branch_axial).copy(),
        }
    frame = pd.DataFrame(rows, columns=_COLUMNS)
    return UniaxialResult(
        frame=frame,
        snapshots=snapshots,
        n_steps=counters["steps"],
        n_evaluations=counters["evaluations"],
        n_rejected=counters["rejected"],
        wall_time_s=time.perf_counter() - start,
    )


def branch_stress_distribution(snapshot: dict) -> pd.DataFrame:
    """Fig. 4b: branch stresses at a snapshot, normalised by their sum, against tau_i."""
    s = np.asarray(snapshot["branch_axial_stress_MPa"], float)
    total = s.sum()
    return pd.DataFrame(
        {
            "tau_s": snapshot["tau_s"],
            "branch_stress_MPa": s,
            "normalised": s / total if total != 0 else np.full(s.shape, np.nan),
        }
    )
