"""Tests of a thermorheologically complex truth (a shift law per process).

The responses of ``data/reference/virtual_complex.yaml`` are checked against an
independent route that reads the YAML itself, writes each process's shift law from its
formula and integrates each process over log10 tau with adaptive scipy quadrature (never
the generator's trapezoidal grid or its grouping into simple truths). Then: a complex truth
whose processes share one law is the simple truth; bad files fail naming the file and the
key; what has no meaning for a complex truth (a true log10 a(T), a one-law card, shift
factors) is refused or left out; and a coverage realisation on the complex truth judges
E(t), E' and tan d but no log10 a(T).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers.specimens import truth_variant
from scipy import integrate
from scipy.stats import norm

from smpvisco.analysis.uncertainty import coverage_realisations, replicate_predictions
from smpvisco.core.errors import InputError
from smpvisco.synthetic import truth_ensemble, truth_file, truth_response, virtual

ROOT = Path(__file__).resolve().parents[1]
COMPLEX = ROOT / "data" / "reference" / "virtual_complex.yaml"
KINKED = ROOT / "data" / "reference" / "virtual_kinked.yaml"
R_GAS = 8.314462618


def _piecewise(law: dict):
    """log10 a(T) of a piecewise law from its formula: Arrhenius below T_g, WLF above, each
    0 at T_g, minus its value at T_ref."""
    slope = law["Ea"] / (R_GAS * math.log(10.0))
    Tg, C1, C2 = law["T_g"], law["C1"], law["C2"]

    def f(T):
        if T < Tg:
            return slope * (1.0 / (T + 273.15) - 1.0 / (Tg + 273.15))
        return -C1 * (T - Tg) / (C2 + T - Tg)

    return lambda T: f(T) - f(law["T_ref"])


class IndependentComplexTruth:
    """E(t, T) = E_inf + sum_p integral h10_p(s) exp(-t / (10^s a_p(T))) ds, by scipy.quad."""

    def __init__(self, path):
        raw = yaml.safe_load(Path(path).read_text())
        self.E_inf, self.E_neq = raw["E_inf_MPa"], raw["E_neq_total_MPa"]
        self.processes = [
            (p["center_log10_tau"], p["width_decades"], p["weight"], _piecewise(p["shift"]))
            for p in raw["processes"]
        ]

    def _sum(self, integrand, T):
        total = 0.0
        for c, w, m, log10a in self.processes:
            la = log10a(T)
            val, _ = integrate.quad(
                lambda s, c=c, w=w, m=m, la=la: (
                    self.E_neq * m * norm.pdf(s, c, w) * integrand(s + la)
                ),
                c - 15 * w,
                c + 15 * w,
                points=[c],
                limit=400,
                epsabs=0.0,
                epsrel=1e-12,
            )
            total += val
        return total

    def E(self, t, T):
        return self.E_inf + self._sum(lambda s: math.exp(-t / 10.0**s), T)

    def dynamic(self, omega, T):
        def storage(s):
            x = omega * 10.0**s
            return x * x / (1.0 + x * x)

        def loss(s):
            x = omega * 10.0**s
            return x / (1.0 + x * x)

        return self.E_inf + self._sum(storage, T), self._sum(loss, T)


@pytest.fixture(scope="module")
def spec():
    return truth_file.load_truth(COMPLEX)


@pytest.fixture(scope="module")
def independent():
    return IndependentComplexTruth(COMPLEX)


def test_the_complex_truth_loads_with_a_law_per_process_and_none_for_the_specimen(spec):
    assert not spec.thermorheologically_simple and spec.shift is None
    assert [p.shift.kind for p in spec.processes] == ["piecewise", "piecewise"]
    groups = spec.shift_groups()
    assert [len(members) for _, members in groups] == [1, 1]
    # the chain modes' law is 0.9 times the segmental one at every temperature
    T = np.linspace(30.0, 140.0, 23)
    segmental, chain = (law.log10a(T) for law, _ in groups)
    assert np.allclose(chain, 0.9 * segmental, rtol=1e-12, atol=1e-12)
    # a simple truth keeps its one law and processes without one of their own
    kinked = truth_file.load_truth(KINKED)
    assert kinked.thermorheologically_simple
    assert all(p.shift is None for p in kinked.processes)
    assert kinked.shift_groups() == [(kinked.shift, kinked.processes)]


@pytest.mark.parametrize("T", [40.0, 80.0, 85.0, 95.0, 120.0])
def test_relaxation_modulus_is_the_sum_of_the_processes_each_with_its_law(spec, independent, T):
    t = np.logspace(-2.0, 5.0, 8)
    got = truth_response.relaxation_modulus(spec, t, T)
    want = np.array([independent.E(ti, T) for ti in t])
    assert np.allclose(got, want, rtol=1e-9, atol=0.0)


def test_dynamic_moduli_are_the_sum_of_the_processes_each_with_its_law(spec, independent):
    omega = 2.0 * math.pi
    T = np.array([30.0, 70.0, 85.0, 95.0, 105.0, 120.0, 140.0])
    storage, loss = truth_response.dynamic_moduli(spec, omega, T)
    want = np.array([independent.dynamic(omega, Ti) for Ti in T])
    assert np.allclose(storage, want[:, 0], rtol=1e-9, atol=0.0)
    # E'' deep in the glass is small: the tail cut's absolute error (module docstring)
    assert np.allclose(loss, want[:, 1], rtol=1e-8, atol=1e-9)


def test_ramp_stress_is_the_convolution_of_the_complex_modulus(spec, independent):
    # sigma(t) = eps0 / t_r integral_a^t E_T(v) dv, a = max(0, t - t_r), D = t - a; per
    # exponential the time integral is tau' e^{-a/tau'} (1 - e^{-D/tau'})
    eps0, rise, T = 0.003, 1.0, 95.0
    t = np.array([0.3, 1.0, 2.5, 40.0, 900.0])
    got = truth_response.ramp_stress(spec, t, T, eps0, rise)
    for ti, gi in zip(t, got, strict=True):
        a = max(0.0, ti - rise)
        D = ti - a

        def history(u, a=a, D=D):
            tau = 10.0**u
            return tau * math.exp(-a / tau) * -math.expm1(-D / tau)

        want = eps0 / rise * (independent.E_inf * D + independent._sum(history, T))
        assert gi == pytest.approx(want, rel=1e-9)


def test_processes_sharing_one_law_respond_as_the_simple_truth():
    simple = truth_file.load_truth(KINKED)
    one_law = replace(
        simple,
        shift=None,
        processes=tuple(replace(p, shift=simple.shift) for p in simple.processes),
    )
    assert not one_law.thermorheologically_simple and len(one_law.shift_groups()) == 1
    t, T = np.logspace(-1.0, 4.0, 6), np.array([50.0, 85.0, 110.0])
    for T_i in T:
        assert np.allclose(
            truth_response.relaxation_modulus(one_law, t, T_i),
            truth_response.relaxation_modulus(simple, t, T_i),
            rtol=1e-13,
        )
        assert np.allclose(
            truth_response.ramp_stress(one_law, t, T_i, 0.003, 1.0),
            truth_response.ramp_stress(simple, t, T_i, 0.003, 1.0),
            rtol=1e-13,
        )
    assert np.allclose(
        truth_response.dynamic_moduli(one_law, 2.0 * math.pi, T),
        truth_response.dynamic_moduli(simple, 2.0 * math.pi, T),
        rtol=1e-13,
    )


def test_bad_complex_truth_files_name_the_file_and_the_key(tmp_path):
    def both(raw):
        raw["shift"] = {"kind": "arrhenius", "Ea": 1.0e5, "T_ref": 85.0}

    def one_missing(raw):
        del raw["processes"][1]["shift"]

    def none(raw):
        for p in raw["processes"]:
            del p["shift"]

    def bad_kind(raw):
        raw["processes"][1]["shift"]["kind"] = "vogel_fulcher"

    def singular(raw):
        raw["processes"][1]["shift"] = {"kind": "wlf", "C1": 10.0, "C2": 30.0, "T_ref": 85.0}

    for edit, where, words in [
        (both, "processes[0].shift", "a process has its own shift law while the specimen"),
        (one_missing, "processes[1].shift", "a thermorheologically complex truth"),
        (none, "shift", "no shift law"),
        (bad_kind, "processes[1].shift.kind", "unknown shift function kind 'vogel_fulcher'"),
        (singular, "protocol", "protocol temperatures: WLF shift evaluated at or below"),
    ]:
        path = truth_variant(COMPLEX, tmp_path, edit)
        with pytest.raises(InputError) as info:
            truth_file.load_truth(path)
        assert str(info.value).startswith(f"{path}:{where}: {words}"), str(info.value)


def test_what_needs_one_shift_law_refuses_a_complex_truth(spec, tmp_path):
    with pytest.raises(ValueError, match="thermorheologically complex"):
        truth_response.dense_prony(spec)
    with pytest.raises(ValueError, match="no master curve and no shift factors"):
        virtual.generate_master_curve(COMPLEX, tmp_path)
    # the raw data a realisation draws are written as for any truth
    written = virtual.generate(spec, tmp_path / "raw", seed=5)
    assert len(written) == len(spec.protocol.temperatures) + 1


def test_a_drawn_complex_truth_scales_every_process_law_by_one_factor(spec):
    perturbation = {
        "seed": 3,
        "centre_sd_decades": 0.2,
        "width_log_sd": 0.05,
        "weight_log_sd": 0.1,
        "E_inf_log_sd": 0.05,
        "shift_relative_sd": 0.05,
    }
    drawn = truth_ensemble.perturbed_truth(spec, perturbation, 0)
    assert drawn.shift is None
    T = np.linspace(30.0, 140.0, 12)
    factors = [
        new.shift.log10a(T)[0] / old.shift.log10a(T)[0]
        for new, old in zip(drawn.processes, spec.processes, strict=True)
    ]
    assert factors[0] != 1.0 and factors[0] == pytest.approx(factors[1], rel=1e-12)
    recorded = truth_ensemble.truth_parameters(drawn)
    assert recorded["shift"] is None
    assert [p["shift"]["kind"] for p in recorded["processes"]] == ["piecewise", "piecewise"]


def _kinked_protocol_config() -> dict:
    """config.yaml set for the kinked specimen's protocol (benchmarks/coverage_kinked.py)."""
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["dataset"] = {**config["dataset"], "name": "virtual_complex", "temperature_sweep": None}
    config["mastercurve"] = {
        **config["mastercurve"],
        "T_ref": 85.0,
        "T_g": 85.0,
        "selected_fit": "best",
    }
    config["dma"] = {**config["dma"], "T_min": 30.0, "T_max": 140.0}
    config["prony_least_squares"] = {**config["prony_least_squares"], "card": True}
    return config


def test_a_realisation_on_the_complex_truth_judges_no_shift_factor(spec):
    result = coverage_realisations.realisation(
        COMPLEX, _kinked_protocol_config(), 1000, replicates=3, bootstrap_seed=7
    )
    judged = {"log10_E", "storage_MPa", "tan_delta"}
    assert set(result["covered"]) == judged
    assert set(result["point_error"]) == judged and set(result["margin"]) == judged
    # the truth it is judged against is the two-law truth: E(t) at T_ref, E' at 1 Hz
    grid = result["grid"]
    grid_ = replicate_predictions.PredictionGrid.from_dict(grid)
    truth = coverage_realisations.truth_values(spec, grid_, result["temperature_C_segments"], 85.0)
    assert "log10_aT" not in truth
    storage, _ = truth_response.dynamic_moduli(
        spec, 2.0 * math.pi * grid["frequency_hz"], np.asarray(grid["temperatures_C"])
    )
    assert np.array_equal(truth["storage_MPa"], storage)


def test_the_truth_checks_refuse_a_complex_truth_by_name(spec):
    """shift_vs_truth and spectrum_vs_truth compare against the one law a complex truth
    does not have: a clear refusal, not an AttributeError deep inside."""
    from smpvisco.analysis.checks import evaluation

    with pytest.raises(ValueError, match="virtual_complex.*thermorheologically complex"):
        evaluation.shift_vs_truth(spec, None, None, 85.0)
    with pytest.raises(ValueError, match="no single log10 a"):
        evaluation.spectrum_vs_truth(spec, None, 85.0)
