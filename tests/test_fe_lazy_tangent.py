"""Newton's lazy tangent (fe.newton.newton(lazy_tangent=True)): a trial predicted to
converge is evaluated without the tangent. It must change nothing but the work: the same
iterates, residuals and inertia bitwise, through a whole protocol the same steps."""

import numpy as np
import pandas as pd

from smpvisco.fe import stepping
from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.fe.mesh import build_block_cell
from smpvisco.fe.newton import _expects_convergence, newton
from smpvisco.fe.problem import Problem
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import build_protocol

MAT = ViscoelasticMaterial(0.1, 300.0, G=np.array([2.0, 1.0]), tau=np.array([30.0, 3.0]))


def _problem():
    cell = build_block_cell(n=2, size=1.0, thickness=0.5, layers=1)
    return Problem.build(cell, constitutive_from_material(MAT), in_plane="free")


def test_prediction_needs_two_decreasing_residuals():
    assert not _expects_convergence([1.0], 1.0)
    assert not _expects_convergence([1.0, 2.0], 10.0)  # not converging
    assert _expects_convergence([1.0, 1e-3], 1e-9)  # r_next ~ 1e-9
    assert not _expects_convergence([1.0, 1e-3], 1e-10)


def test_lazy_newton_is_bitwise_the_eager_one():
    problem = _problem()
    state = problem.constitutive.initial_state((problem.cell.n_elements, problem.disc.n_quad))
    a = np.zeros(problem.n)
    pv = problem.prescribed_values(-0.05 * problem.cell.geometry.thickness)
    eager = newton(problem, a, pv, state, 2.0)
    lazy = newton(problem, a, pv, state, 2.0, lazy_tangent=True)
    assert eager.converged and lazy.converged
    assert np.array_equal(eager.a, lazy.a)
    assert eager.residuals == lazy.residuals and eager.iterations == lazy.iterations
    assert eager.negative_pivots == lazy.negative_pivots
    assert np.array_equal(eager.evaluation.r, lazy.evaluation.r)
    assert np.array_equal(np.asarray(eager.evaluation.state), np.asarray(lazy.evaluation.state))
    assert eager.evaluation.K is not None


def _run(monkeypatch, lazy):
    """The mini protocol with the stepper's Newton lazy or not; (run, tangent-less calls)."""
    monkeypatch.setattr(
        stepping, "newton", lambda *a, **kw: newton(*a, **{**kw, "lazy_tangent": lazy})
    )
    without = []
    evaluate = Problem.evaluate

    def counted(self, *args, tangent=True, **kw):
        without.append(not tangent)
        return evaluate(self, *args, tangent=tangent, **kw)

    monkeypatch.setattr(Problem, "evaluate", counted)
    protocol = build_protocol(
        "mini",
        {
            "initial_temperature_C": 100.0,
            "segments": [
                {
                    "name": "compress",
                    "kind": "strain_ramp",
                    "strain_target": -0.1,
                    "duration_s": 20.0,
                },
                {"name": "release", "kind": "release", "duration_s": 10.0},
            ],
        },
    )
    run = stepping.run_membrane_protocol(
        _problem(), protocol, ShiftFunction.polynomial([-0.1, 10.0])
    )
    monkeypatch.undo()
    return run, sum(without)


def test_a_protocol_takes_the_same_steps_with_fewer_tangents(monkeypatch):
    eager, eager_without = _run(monkeypatch, False)
    lazy, lazy_without = _run(monkeypatch, True)
    # the release's reactions are evaluated without the tangent on both routes
    assert lazy_without > eager_without
    assert np.array_equal(eager.final_a, lazy.final_a)
    assert len(eager.steps) == len(lazy.steps) > 5
    rows_e, rows_l = pd.DataFrame(eager.steps), pd.DataFrame(lazy.steps)
    timing = [c for c in rows_e.columns if "wall" in c]
    assert rows_e.drop(columns=timing).equals(rows_l.drop(columns=timing))  # NaN == NaN
