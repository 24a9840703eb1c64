"""Time stepping through a thermo-mechanical protocol: reduced time, release, free recovery
(against an independent material-point route), breakpoints, failure with saved state, and
the written artifacts."""

import json

import meshio
import numpy as np
import pandas as pd
import pytest
from scipy.optimize import fsolve

from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.fe.mesh import CellGeometry, build_block_cell, build_unit_cell
from smpvisco.fe.newton import SolverOptions
from smpvisco.fe.output import write_run
from smpvisco.fe.problem import Problem
from smpvisco.fe.stepping import (
    FESolveError,
    MembraneSolveOptions,
    MembraneStepper,
    RunRecorder,
    SteppingOptions,
    reduced_time_increment,
    run_membrane_protocol,
)
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.mechanics.material import ViscoelasticMaterial, evaluate, initial_state
from smpvisco.mechanics.protocols import build_protocol

MAT = ViscoelasticMaterial(0.1, 300.0, G=np.array([2.0, 1.0]), tau=np.array([30.0, 3.0]))
SHIFT = ShiftFunction.polynomial([-0.1, 10.0])  # log10 a = -0.1 (T - 100)
PROTOCOL = build_protocol(
    "mini",
    {
        "initial_temperature_C": 100.0,
        "segments": [
            {"name": "compress", "kind": "strain_ramp", "strain_target": -0.2, "duration_s": 20.0},
            {
                "name": "cool",
                "kind": "temperature_ramp",
                "temperature_target_C": 60.0,
                "rate_C_per_min": 60.0,
                "control": "strain",
            },
            {"name": "release", "kind": "release", "duration_s": 10.0},
            {
                "name": "heat",
                "kind": "temperature_ramp",
                "temperature_target_C": 110.0,
                "rate_C_per_min": 30.0,
                "control": "force",
            },
            {"name": "hold", "kind": "hold", "duration_s": 600.0, "control": "force"},
        ],
    },
)


def test_reduced_time_increment_exact_for_linear_log_shift():
    shift = ShiftFunction.polynomial([-0.05, 3.0])  # log10 a linear in T
    T0, T1, dt = 40.0, 44.0, 240.0
    beta = -0.05 * (T1 - T0) / dt  # d log10 a / dt
    exact = (10.0 ** -(shift.log10a(T0))) * (1 - 10.0 ** (-beta * dt)) / (beta * np.log(10))
    # 6-point Gauss on a smooth exponential over 0.2 decades: error ~1e-14 relative
    assert abs(reduced_time_increment(shift, T0, T1, dt) - exact) < 1e-12 * exact
    assert reduced_time_increment(None, 1.0, 2.0, 3.0) == 3.0


MINI_OPTIONS = MembraneSolveOptions(
    stepping=SteppingOptions(max_strain_increment=0.02, max_temperature_increment_C=2.0),
    solver=SolverOptions(rtol=1e-11),
    breakpoints_C=[75.0, 90.0],
)


def mini_problem():
    cell = build_block_cell(n=1, size=1.0, thickness=1.0, layers=1)
    return Problem.build(cell, constitutive_from_material(MAT), in_plane="free")


@pytest.fixture(scope="module")
def mini_run():
    problem = mini_problem()
    run = run_membrane_protocol(problem, PROTOCOL, SHIFT, MINI_OPTIONS)
    return problem, run


@pytest.fixture(scope="module")
def mini_steps():
    """The stepper's own sequence for the mini protocol, on a fresh problem."""
    problem = mini_problem()
    return problem, list(MembraneStepper(problem, PROTOCOL, SHIFT, MINI_OPTIONS).steps())


def _stress(l_t, l_z, state, dt):
    F = np.diag([l_t, l_t, l_z])[:, :, None]
    return evaluate(MAT, F, state, dt, volumetric=True, tangent=False)


def _solved(equations, x0):
    """fsolve with its convergence flag and residual checked. xtol 1e-10: at 1e-12 the
    relative step test sits at round-off and fsolve stops with "not making good progress"
    (flag 5) although the residual is ~1e-14 MPa; at 1e-10 every call converges (flag 1)
    with residuals <= 9e-13 MPa on stresses of ~0.1-1 MPa."""
    x, info, flag, message = fsolve(equations, x0, xtol=1e-10, full_output=True)
    assert flag == 1, message
    assert np.abs(info["fvec"]).max() < 1e-10, info["fvec"]
    return x


def _material_point(steps):
    """Uniaxial stress (strain control) / free (force control) material point, same steps."""
    state = initial_state(MAT, (1,))
    out = []
    lat, lam, P0 = 1.0, 1.0, None
    release = steps[steps["segment"] == "release"]
    t_rel0 = release["time_s"].min() - release["dt_s"].iloc[0]
    duration = 10.0
    for _, row in steps.iloc[1:].iterrows():
        dt = row["dt_reduced"]
        if row["segment"] in ("compress", "cool"):
            lam = 1.0 + row["strain"]
            lat = _solved(
                lambda x, lam=lam, state=state, dt=dt: [_stress(x[0], lam, state, dt).P[0, 0, 0]],
                [lat],
            )[0]
            P0 = _stress(lat, lam, state, dt).P[2, 2, 0]
        else:
            s = (row["time_s"] - t_rel0) / duration if row["segment"] == "release" else 1.0
            target = P0 * max(1.0 - s, 0.0)

            def eqs(x, state=state, dt=dt, target=target):
                P = _stress(x[0], x[1], state, dt).P
                return [P[0, 0, 0], P[2, 2, 0] - target]

            lat, lam = _solved(eqs, [lat, lam])
        state = _stress(lat, lam, state, dt).state
        out.append(lam - 1.0)
    return np.array(out)


def test_protocol_matches_material_point_route(mini_run):
    problem, run = mini_run
    steps = pd.DataFrame(run.steps)
    assert run.status == "completed"
    strain_mp = _material_point(steps)
    # both routes solve their equations to ~1e-11 (FE Newton rtol; the reference's flag and
    # residual are checked in _solved); measured agreement 4.9e-12, demanded 1e-9
    np.testing.assert_allclose(steps["strain"].iloc[1:], strain_mp, atol=1e-9)
    # something happened: the release keeps most of the strain (fixity), heating and the
    # hold at 110 degC recover it (recovery time ~ tau (G_eq + G_i) / G_eq ~ 60 s there)
    fixed = steps[steps["segment"] == "release"]["strain"].iloc[-1]
    assert fixed < -0.05 and abs(steps["strain"].iloc[-1]) < 0.05 * abs(fixed)


def test_release_ends_traction_free(mini_run):
    problem, run = mini_run
    final = run.final_problem
    assert not final.dofmap.top_controlled
    f = final.nodal_forces(run.final_a, final.prescribed_values(), run.final_state, 0.0)
    top = problem.cell.top_nodes()
    # Newton rtol 1e-11 on internal forces of size ~G * area: reactions vanish to that level
    assert np.abs(f[top, 2]).max() < 1e-8


def test_breakpoints_and_segment_ends_are_hit(mini_run):
    _, run = mini_run
    temps = [s.temperature_C for s in run.snapshots]
    assert any(abs(T - 75.0) < 1e-9 for T in temps)
    assert any(abs(T - 90.0) < 1e-9 for T in temps)
    labels = [s.label for s in run.snapshots]
    for name in ("compress", "cool", "release", "heat", "hold"):
        assert name in labels


def test_failure_raises_with_last_converged_state(tmp_path):
    cell = build_unit_cell(CellGeometry(n_theta=4, n_radial=2))
    problem = Problem.build(cell, constitutive_from_material(MAT), in_plane="fixed")
    crush = build_protocol(
        "crush",
        {
            "initial_temperature_C": 100.0,
            "segments": [
                {"name": "crush", "kind": "strain_ramp", "strain_target": -0.5, "duration_s": 1.0}
            ],
        },
    )
    # 50 % thickness compression in one step with two Newton iterations cannot converge
    with pytest.raises(FESolveError, match="crush.*last converged state") as info:
        run_membrane_protocol(
            problem,
            crush,
            SHIFT,
            MembraneSolveOptions(
                stepping=SteppingOptions(
                    max_strain_increment=0.5, first_step_fraction=1.0, max_cutbacks=1
                ),
                solver=SolverOptions(max_iterations=2),
            ),
        )
    run = info.value.run
    assert run.status == "failed" and len(run.steps) >= 1
    assert run.final_displacement is not None
    paths = write_run(run, tmp_path)
    assert pd.read_csv(paths["steps"]).shape[0] == len(run.steps)


def test_written_artifacts(mini_run, tmp_path):
    _, run = mini_run
    paths = write_run(run, tmp_path)
    steps = pd.read_csv(paths["steps"])
    assert {
        "time_s",
        "temperature_C",
        "newton_iterations",
        "residual_first",
        "residual_last",
    } <= set(steps.columns)
    holes = pd.read_csv(paths["holes"])
    assert holes.empty or {"aspect_ratio", "orientation_deg"} <= set(holes.columns)
    with meshio.xdmf.TimeSeriesReader(str(paths["xdmf"])) as reader:
        points, cells = reader.read_points_cells()
        assert reader.num_steps == len(run.snapshots)
        t, pdata, cdata = reader.read_data(reader.num_steps - 1)
        np.testing.assert_allclose(pdata["displacement"], run.snapshots[-1].displacement)
        assert "pressure" in cdata
    assert json.loads(json.dumps(run.branch_switches)) == run.branch_switches


def test_stepper_yields_what_the_recorder_writes(mini_run, mini_steps):
    _, run = mini_run
    _, results = mini_steps
    # one result per recorded row, same numbers (the recorder adds nothing to the stepping)
    assert [r.step for r in results] == list(range(len(run.steps)))
    for r, row in zip(results, run.steps, strict=True):
        eq = r.equilibrium
        assert (row["segment"], row["control"]) == (r.segment, r.control)
        assert (row["time_s"], row["temperature_C"]) == (eq.time_s, eq.temperature_C)
        assert (row["dt_s"], row["dt_reduced"]) == (r.dt_s, r.dt_reduced)
        assert (row["newton_iterations"], row["cutbacks"]) == (r.newton_iterations, r.cutbacks)
        assert len(row["residuals"].split()) == len(r.residuals)
        if r.residuals:
            assert row["residual_first"] == r.residuals[0]
            assert row["residual_last"] == r.residuals[-1]
    # the states the protocol asks for are exactly the snapshots of a run without snapshot_every
    asked = [(r.step, r.snapshot) for r in results if r.snapshot is not None]
    assert [(s.step, s.label) for s in run.snapshots] == asked
    assert asked[0] == (0, "initial") and asked[-1] == (results[-1].step, "hold")
    np.testing.assert_array_equal(results[-1].equilibrium.displacement(), run.final_displacement)


def test_recorder_adds_every_nth_snapshot_and_reports_progress(mini_steps):
    problem, results = mini_steps
    seen = []
    recorder = RunRecorder(problem, snapshot_every=5, progress=seen.append)
    for r in results:
        recorder.record(r)
    last = results[-1]
    run = recorder.finish(last.equilibrium, last.step, status="completed", message="done")
    assert run.status == "completed" and run.final_problem is last.equilibrium.problem
    assert seen == run.steps[1:]  # every step but the initial state, in order
    labels = {s.step: s.label for s in run.snapshots}
    for r in results:
        if r.snapshot is not None:
            assert labels[r.step] == r.snapshot
        elif r.step % 5 == 0:
            assert labels[r.step] == f"{r.segment}@{r.equilibrium.temperature_C:.4g}C"
        else:
            assert r.step not in labels
    holes = {row["step"] for row in run.holes}
    assert holes <= {r.step for r in results}


def test_stepper_is_lazy_and_tracks_the_last_yielded_state():
    stepper = MembraneStepper(mini_problem(), PROTOCOL, SHIFT, MINI_OPTIONS)
    steps = stepper.steps()
    first = [next(steps) for _ in range(3)]
    assert stepper.step == 2 and stepper.current is first[-1].equilibrium
    assert first[-1].equilibrium.time_s > first[1].equilibrium.time_s > 0.0


def test_strain_control_after_release_is_refused():
    protocol = build_protocol(
        "bad",
        {
            "initial_temperature_C": 100.0,
            "segments": [
                {"name": "press", "kind": "strain_ramp", "strain_target": -0.05, "duration_s": 5},
                {"name": "release", "kind": "release", "duration_s": 2.0},
                {"name": "again", "kind": "strain_ramp", "strain_target": -0.1, "duration_s": 5},
            ],
        },
    )
    with pytest.raises(FESolveError, match="'again': strain control after") as info:
        run_membrane_protocol(mini_problem(), protocol, SHIFT, MINI_OPTIONS)
    run = info.value.run
    assert run.status == "running"  # nothing failed to converge: no state is saved
    assert {row["segment"] for row in run.steps} == {"initial", "press", "release"}
