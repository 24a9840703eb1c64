"""Tests of the two-process candidate beside the single master curve.

On the thermorheologically complex virtual specimen (two processes, a shift law each) the
data must prefer two processes, and the two-process model must be much closer to the truth
than the single master curve, so that their difference measures the card's superposition
error; on a thermorheologically simple specimen they must not. The truth is computed by
:mod:`smpvisco.synthetic.truth_response`, an independent quadrature of the truth's
spectrum. The numerics are checked by independent routes: Kaufman's Jacobian against
finite differences of the residual at an exact fit, the warm-started active-set solve
against NNLS from scratch, each law family's parameters against the law they came from.
"""

from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import nnls

from smpvisco.analysis.uncertainty import superposition_bands
from smpvisco.analysis.uncertainty.replicate_predictions import PredictionGrid
from smpvisco.analysis.uncertainty.total_bands import local_envelope
from smpvisco.identification.chain import shift_data
from smpvisco.identification.dataset import load_dataset
from smpvisco.identification.shift import two_process, two_process_predictions
from smpvisco.synthetic import truth_file, truth_response, virtual

ROOT = Path(__file__).resolve().parents[1]
COMPLEX = ROOT / "data" / "reference" / "virtual_complex.yaml"
KINKED = ROOT / "data" / "reference" / "virtual_kinked.yaml"
SEED = 1000


def _config(name: str) -> dict:
    """config.yaml set for the kinked specimens' protocol (benchmarks/coverage_kinked.py)."""
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["dataset"] = {**config["dataset"], "name": name, "temperature_sweep": None}
    config["mastercurve"] = {**config["mastercurve"], "T_ref": 85.0, "T_g": 85.0}
    config["mastercurve"]["selected_fit"] = "best"
    return config


def _shifted(truth: Path):
    spec = truth_file.load_truth(truth)
    config = _config(spec.name)
    with tempfile.TemporaryDirectory() as tmp:
        virtual.generate(spec, tmp, seed=SEED)
        options = {**config["dataset"], **config["ingest"]}
        segments, _ = load_dataset(Path(tmp) / "relaxation", "segments", options)
    return spec, shift_data(segments, config, source=f"{spec.name} seed {SEED}")


@pytest.fixture(scope="module")
def complex_run():
    return _shifted(COMPLEX)


@pytest.fixture(scope="module")
def kinked_run():
    return _shifted(KINKED)


def _grid(record) -> PredictionGrid:
    lo, hi = record["log10_t_reduced_range"]
    return PredictionGrid(
        log10_t=np.linspace(lo, hi, 41),
        temperatures_C=np.arange(30.0, 140.01, 2.5),
        frequency_hz=1.0,
        cell_average=False,
    )


def _truth(spec, grid: PredictionGrid) -> dict:
    storage, loss = truth_response.dynamic_moduli(
        spec, 2.0 * np.pi * grid.frequency_hz, grid.temperatures_C
    )
    t = 10.0**grid.log10_t
    return {
        "log10_E": np.log10(truth_response.relaxation_modulus(spec, t, T=85.0)),
        "storage_MPa": np.asarray(storage),
        "tan_delta": np.asarray(loss) / np.asarray(storage),
    }


def test_a_complex_specimen_prefers_two_processes(complex_run):
    _, shifted = complex_run
    record = shifted.shift_fit["two_process"]
    # measured: delta AICc about -1500 on 874 points; the noise is 0.3 % per point, and the
    # single master curve misses the isotherms by up to 5 times that
    assert record["delta_aicc"] < -100
    assert record["weight_two"] > 0.999
    assert shifted.metrics["two_process_weight"] == record["weight_two"]


def test_the_two_process_model_is_closer_to_the_complex_truth_than_one_master_curve(
    complex_run,
):
    spec, shifted = complex_run
    record = shifted.shift_fit["two_process"]
    grid = _grid(record)
    truth = _truth(spec, grid)
    single = two_process_predictions.model_predictions(record, "single", grid)
    two = two_process_predictions.model_predictions(record, "two", grid)
    inside = two_process_predictions.within_data(record, grid)
    # E(t) at T_ref in decades, E' relative: the single master curve is off by up to 0.066
    # decades and 14 % (the chain modes misplaced); the two-process model's own error is
    # its hard-to-pin second law outside the isotherms where both processes show (measured
    # 0.012 decades and 4 %). A factor 2.5 between the two leaves room for other seeds.
    errors = {}
    for key in ("log10_E", "storage_MPa"):
        scale = 1.0 if key == "log10_E" else truth[key][inside[key]]
        e1 = np.abs(single[key][inside[key]] - truth[key][inside[key]]) / scale
        e2 = np.abs(two[key][inside[key]] - truth[key][inside[key]]) / scale
        errors[key] = (float(np.max(e1)), float(np.max(e2)))
        assert np.max(e2) * 2.5 < np.max(e1), (key, errors[key])
    assert errors["log10_E"][0] > 0.03  # the error the widening must hold is there


def test_a_simple_specimen_does_not_prefer_two_processes(kinked_run):
    _, shifted = kinked_run
    record = shifted.shift_fit["two_process"]
    # one law for every mode: the second law buys only noise, and AICc prefers one process
    # (measured here: delta AICc +1.8, weight 0.29; 3e-8 to 0.03 on the workflow's simple
    # specimens)
    assert record["delta_aicc"] > 0 and record["weight_two"] < 0.5
    errors = superposition_bands.superposition_errors(record, _grid(record))
    # E(t) at T_ref is measured at every reduced time and both models hold it: the
    # widening stays within the noise band's size (0.001-0.002 decades; measured 0.0008)
    assert np.max(errors["log10_E"]) < 0.002


def _exact_problem(record: dict, shifted, two: bool):
    """The hypothesis at the record's parameters, on points the model reproduces exactly."""
    points = two_process.SegmentPoints.from_master_curve(shifted.master_curve, shifted.factors)
    family = two_process.law_family(shifted.shift_fit)
    first = family.law(family.start())
    model = record["two" if two else "single"]
    hypothesis = two_process._Hypothesis(points, family, first, two)
    free = np.arange(points.temperature_C.size) != points.reference
    p = np.asarray(model["residual_shift"])[free]
    if two:
        law2 = two_process.LawFamily(family.kind, {**model["laws"][1], "T_ref": 85.0})
        p = np.concatenate([p, law2.start()])
    log10_tau = np.asarray(record["log10_tau"])
    design = two_process._design(points, log10_tau, hypothesis.shifts(p))
    exact = design[: points.E.size] @ np.asarray(model["moduli"]) * points.E
    hypothesis = replace(hypothesis, points=replace(points, E=exact))
    return two_process._Problem(hypothesis, log10_tau), p


def test_kaufman_jacobian_leads_to_the_minimum_finite_differences_find(complex_run):
    """Kaufman's Jacobian drops the term of the residual, which the ill-conditioned
    exponential design amplifies: it is a search direction, not the exact derivative. Its
    use is right when the iteration reaches the minimum that a finite-difference Jacobian
    (an independent route, many more NNLS solves) reaches from the same start."""
    from scipy.optimize import least_squares

    _, shifted = complex_run
    record = shifted.shift_fit["two_process"]
    problem, p = _exact_problem(record, shifted, False)
    points = two_process.SegmentPoints.from_master_curve(shifted.master_curve, shifted.factors)
    problem = two_process._Problem(replace(problem.hypothesis, points=points), problem.log10_tau)
    start = p + 0.02
    kaufman = least_squares(problem.residual, start, jac=problem.jacobian)
    numeric = least_squares(problem.residual, start, jac="2-point")
    # the same minimum (measured: equal to 8 digits, for two processes too): costs to 1e-6,
    # below the 1e-4 of the sum of squares that AICc needs (the module's COST_TOLERANCE)
    assert kaufman.cost == pytest.approx(numeric.cost, rel=1e-6)


def test_the_warm_active_set_solve_is_the_nnls_solution(complex_run):
    _, shifted = complex_run
    record = shifted.shift_fit["two_process"]
    problem, p = _exact_problem(record, shifted, True)
    previous = problem.evaluate(p)["moduli"] > 0
    moved = p + 0.01  # a step of the iteration: the shifts move, the active set may not
    shifts = problem.hypothesis.shifts(moved)
    warm, _, design = two_process._moduli(problem.points, problem.log10_tau, shifts, previous)
    target = np.concatenate([np.ones(problem.points.E.size), np.zeros(design.shape[1])])
    cold, _ = nnls(design, target, maxiter=50 * design.shape[1])
    cost = lambda m: float(np.sum((design @ m - target) ** 2))  # noqa: E731
    # the same minimum of a strictly convex problem: costs to rounding, moduli to 1e-6 of
    # the largest (the ridge makes the minimiser unique)
    assert cost(warm) == pytest.approx(cost(cold), rel=1e-9)
    assert np.max(np.abs(warm - cold)) <= 1e-6 * np.max(cold)


@pytest.mark.parametrize(
    "law",
    [
        {"kind": "polynomial", "coefficients": [2e-6, -5e-4, -0.15, 10.0]},
        {"kind": "wlf", "C1": 12.0, "C2": 60.0, "T_ref": 85.0},
        {"kind": "arrhenius", "Ea": 2.0e5, "T_ref": 85.0},
        {"kind": "piecewise", "T_g": 80.0, "Ea": 2.0e5, "C1": 11.0, "C2": 50.0, "T_ref": 85.0},
    ],
)
def test_a_law_family_rebuilds_its_law_from_its_parameters(law):
    family = two_process.LawFamily(law["kind"], {**law, "T_ref": 85.0})
    rebuilt = family.law(family.start())
    T = np.linspace(40.0, 130.0, 20)
    original = two_process_predictions.ShiftFunction.from_dict(law)
    expected = np.asarray(original.log10a(T)) - float(original.log10a(85.0))
    # the polynomial is rebuilt to be 0 at T_ref; the other laws are 0 there by construction
    assert np.allclose(rebuilt.log10a(T), expected, rtol=0, atol=1e-12)


def test_the_bands_widen_by_the_weighted_envelope_inside_the_data(complex_run):
    _, shifted = complex_run
    record = shifted.shift_fit["two_process"]
    grid = _grid(record)
    n = {"log10_E": grid.log10_t.size, "storage_MPa": grid.temperatures_C.size}
    n["tan_delta"] = n["storage_MPa"]
    result = {"levels": [0.9]}
    for key, size in n.items():
        result[key] = {"median": np.zeros(size), "lo_90": -np.ones(size), "hi_90": np.ones(size)}
    superposition_bands.with_superposition_bands(result, shifted.shift_fit, grid)
    single = two_process_predictions.model_predictions(record, "single", grid)
    two = two_process_predictions.model_predictions(record, "two", grid)
    spread = two_process_predictions.model_spread(record, grid)
    inside = two_process_predictions.within_data(record, grid)
    law = two_process_predictions.single_shift(record)
    z90 = 1.6448536269514722  # the normal 95th percentile: each side of a 90 % band
    for key in n:
        position = grid.log10_t if key == "log10_E" else law.log10a(grid.temperatures_C)

        def running_max(values, position=position, key=key):
            # the running maximum written out: over the points within a quarter decade
            values = np.where(inside[key], values, 0.0)
            return np.array(
                [
                    np.max(values[np.abs(position - x) <= 0.125 + 1e-12])
                    for x in np.asarray(position)
                ]
            )

        expected = running_max(np.abs(two[key] - single[key])) + z90 * running_max(spread[key])
        expected *= record["weight_two"]
        assert np.allclose(np.asarray(result[key]["total_hi_90"]) - 1.0, expected, atol=1e-12)
        assert np.allclose(np.asarray(result[key]["total_lo_90"]) + 1.0, -expected, atol=1e-12)
    assert result["superposition"]["weight_two"] == record["weight_two"]


def test_the_sigma_models_give_the_linearised_standard_error(complex_run):
    """The spread of the sigma models (one standard deviation along each principal axis)
    against the delta-method standard error built independently: s^2 (J^T J)^-1 from the
    fit's Jacobian and central-difference derivatives of E(t) with the moduli re-solved."""
    _, shifted = complex_run
    record = shifted.shift_fit["two_process"]
    grid = _grid(record)
    spread = two_process_predictions.model_spread(record, grid)["log10_E"]
    problem, p = _exact_problem(record, shifted, True)
    points = two_process.SegmentPoints.from_master_curve(shifted.master_curve, shifted.factors)
    problem = two_process._Problem(replace(problem.hypothesis, points=points), problem.log10_tau)
    jacobian = problem.jacobian(p)
    r = problem.residual(p)
    covariance = float(r @ r) / (points.E.size - record["two"]["parameters"])
    covariance *= np.linalg.inv(jacobian.T @ jacobian)

    def predict(q):
        model = two_process._model(problem, q)
        return two_process_predictions.model_predictions(record, model, grid)

    derivative = np.zeros((grid.log10_t.size, p.size))
    for k in range(p.size):
        h = 1e-4 * max(abs(p[k]), 1e-2)
        up, down = p.copy(), p.copy()
        up[k] += h
        down[k] -= h
        derivative[:, k] = (predict(up)["log10_E"] - predict(down)["log10_E"]) / (2 * h)
    delta_method = np.sqrt(np.einsum("ik,kl,il->i", derivative, covariance, derivative))
    # one-sigma steps against infinitesimal ones: they differ by the predictions' curvature
    # over one standard deviation and by active-set changes of the moduli (measured ratios
    # 0.57-1.26 where the error is above a tenth of its largest). A factor 2 holds that and
    # still fails an axis lost or mis-scaled (unscaled axes gave 0.08 at short times)
    judged = delta_method > 0.1 * np.max(delta_method)
    ratio = spread[judged] / delta_method[judged]
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio
    # and it bounds the estimated difference loosely: far below it in the transition
    # (measured 0.0046 against 0.054 decades), not zero
    two = two_process_predictions.model_predictions(record, "two", grid)["log10_E"]
    single = two_process_predictions.model_predictions(record, "single", grid)["log10_E"]
    assert 0 < np.max(spread) < 0.5 * np.max(np.abs(two - single))


def test_without_a_record_the_bands_are_unchanged():
    result = {"levels": [0.9], "log10_E": {"median": [0.0], "lo_90": [-1.0], "hi_90": [1.0]}}
    assert superposition_bands.with_superposition_bands(result, {}, None) == {
        "levels": [0.9],
        "log10_E": {"median": [0.0], "lo_90": [-1.0], "hi_90": [1.0]},
    }


def test_the_local_envelope_is_a_running_maximum():
    values = np.array([0.0, 3.0, 0.0, 0.0, 1.0])
    position = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    assert local_envelope(values, position, 1.0).tolist() == [3.0, 3.0, 3.0, 1.0, 1.0]


def test_predictions_outside_what_the_models_see_are_not_judged(complex_run):
    """The glassy end of the sweep (30 degC at 1 Hz: reduced times below every isotherm's
    window) is an extrapolation of both models; the transition (100 degC) is seen."""
    spec, shifted = complex_run
    record = shifted.shift_fit["two_process"]
    grid = _grid(record)
    inside = two_process_predictions.within_data(record, grid)
    T = grid.temperatures_C
    assert not inside["storage_MPa"][T == 30.0][0] and inside["storage_MPa"][T == 100.0][0]
    # where excluded, the single model is indeed far off (it is no card: measured 44-4000
    # MPa at 30 degC over seeds), so a difference there would say nothing of the card
    single = two_process_predictions.model_predictions(record, "single", grid)["storage_MPa"]
    truth = _truth(spec, grid)["storage_MPa"]
    assert abs(single[T == 30.0][0] - truth[T == 30.0][0]) > 10.0
    for lo, hi in two_process_predictions.visible_ranges(record, "two"):
        # each process is seen over most of the 11-decade master curve
        assert hi - lo > 8.0
