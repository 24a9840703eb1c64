"""smpvisco.analysis.checks.evaluation against hand-built truth/recovered pairs with known errors.

Each "recovered" input is the truth of the virtual Nafion specimen with a deliberate error of
known size; the evaluation must report exactly that error (and zero for the exact input, so
a comparison of the truth with itself cannot hide behind a nonzero floor). The specimen's
shift does not vanish at T_ref (eq. 10: log10 a(160) = -0.0918), so an evaluation that mixes
the absolute and T_ref-referenced conventions shows up as a 0.09-decade error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from smpvisco.analysis.checks import evaluation
from smpvisco.synthetic import truth_file, truth_response

REPO = Path(__file__).resolve().parents[1]
SPEC = truth_file.load_truth(REPO / "data/reference/virtual_nafion.yaml")
T_REF = 160.0
T = np.arange(40.0, 191.0, 6.0)
OFFSET = float(SPEC.shift.log10a(T_REF))


class _Shift:
    """A shift function: the truth referenced to T_ref plus ``error`` decades."""

    def __init__(self, error=0.0):
        self.error = error

    def log10a(self, T):
        return SPEC.shift.log10a(np.asarray(T, float)) - OFFSET + self.error


def _factors(error, sigma):
    return pd.DataFrame(
        {
            "temperature_C": T,
            "log10_aT": SPEC.shift.log10a(T) - OFFSET + error,
            "log10_aT_std": sigma,
        }
    )


def test_the_specimen_has_a_shift_offset_at_T_ref():
    assert OFFSET == pytest.approx(-0.0918, abs=1e-4)  # the premise of the tests below


def test_shift_of_the_truth_itself_has_zero_error():
    out = evaluation.shift_vs_truth(SPEC, _factors(0.0, 0.01), _Shift(), T_REF)
    assert out["max_abs_relative"] < 1e-12 and out["fit_max_abs_relative"] < 1e-12
    assert out["z_rms"] < 1e-10
    # with the offset kept, the error is the offset itself
    assert out["max_abs_absolute"] == pytest.approx(abs(OFFSET), rel=1e-12)
    assert out["truth_log10a_at_T_ref"] == pytest.approx(OFFSET) and out["T_ref_C"] == T_REF


def test_shift_errors_and_calibration_of_a_known_error():
    rng = np.random.default_rng(3)
    error = np.where(T == 100.0, 0.2, 0.0)  # one segment 0.2 decades off
    sigma = np.full(T.size, 0.02)
    out = evaluation.shift_vs_truth(SPEC, _factors(error, sigma), _Shift(0.05), T_REF)
    assert out["max_abs_relative"] == pytest.approx(0.2, abs=1e-12)
    assert out["rms_relative"] == pytest.approx(0.2 / np.sqrt(T.size), rel=1e-10)
    assert out["fit_max_abs_relative"] == pytest.approx(0.05, abs=1e-12)
    # z = error / sigma: 10 at one segment, 0 elsewhere
    assert out["z_rms"] == pytest.approx(10.0 / np.sqrt(T.size), rel=1e-10)
    # honest noise: errors drawn with the reported sigma give z_rms ~ 1
    noise = rng.normal(0.0, 0.02, T.size)
    honest = evaluation.shift_vs_truth(SPEC, _factors(noise, sigma), _Shift(), T_REF)
    assert 0.6 < honest["z_rms"] < 1.4  # 26 samples: spread of an RMS ~ 1/sqrt(52) = 14 %
    overstated = evaluation.shift_vs_truth(SPEC, _factors(noise, 10 * sigma), _Shift(), T_REF)
    assert overstated["z_rms"] == pytest.approx(honest["z_rms"] / 10, rel=1e-12)


class _Series:
    """A discrete model: the truth E(t) at T_ref times 10^error, with given E_eq and kappa."""

    def __init__(self, error=0.0, E_eq=None, kappa=None):
        self.error = error
        self.T_ref = T_REF
        self.E_eq = E_eq
        self.kappa = SPEC.kappa if kappa is None else kappa

    def relaxation_modulus(self, t):
        return truth_response.relaxation_modulus(SPEC, t, T=T_REF) * 10.0**self.error


SPAN = (-18.0, 5.3)  # log10 reduced time of the shipped master curve, about


def test_modulus_of_the_truth_itself_and_of_known_errors():
    E_t_max = float(truth_response.relaxation_modulus(SPEC, 10.0 ** SPAN[1], T=T_REF))
    exact = evaluation.modulus_vs_truth(SPEC, _Series(0.0, E_eq=E_t_max), SPAN)
    assert exact["prony_rms_log10E"] < 1e-12 and exact["prony_max_log10E"] < 1e-12
    assert abs(exact["E_eq_rel_to_E_at_t_max"]) < 1e-12 and abs(exact["kappa_rel"]) < 1e-12
    off = evaluation.modulus_vs_truth(
        SPEC, _Series(0.01, E_eq=1.05 * E_t_max, kappa=0.98 * SPEC.kappa), SPAN
    )
    assert off["prony_rms_log10E"] == pytest.approx(0.01, rel=1e-10)
    assert off["prony_max_log10E"] == pytest.approx(0.01, rel=1e-10)
    assert off["E_eq_rel_to_E_at_t_max"] == pytest.approx(0.05, rel=1e-10)
    assert off["kappa_rel"] == pytest.approx(-0.02, rel=1e-10)
    assert off["truth_kappa"] == SPEC.kappa


def _spectrum_frame(error_interior, error_ends):
    """Two routes on a grid of 24 decades; H = truth at tau / a(T_ref) times 10^error."""
    a_ref = float(SPEC.shift.a(T_REF))
    tau = np.logspace(-19.0, 5.0, 97)
    truth = truth_response.cumulative_spectrum(SPEC, tau / a_ref)
    x = np.log10(tau)
    interior = (x >= x.min() + 1.0) & (x <= x.max() - 1.0)
    bump = np.where(interior & (np.abs(x + 8.0) < 0.01), error_interior, 0.0)
    ends = np.where(interior, 0.0, error_ends)
    frames = [
        pd.DataFrame({"route": "exact", "tau_s": tau, "H_MPa": truth}),
        pd.DataFrame({"route": "off", "tau_s": tau, "H_MPa": truth * 10.0 ** (bump + ends)}),
    ]
    return pd.concat(frames, ignore_index=True)


def test_spectrum_error_in_the_interior_only():
    out = evaluation.spectrum_vs_truth(SPEC, _spectrum_frame(0.07, 0.5), T_REF)
    assert out["exact"]["max_abs_log10H"] < 1e-12
    # the 0.5-decade error within one decade of the ends is outside the judged interior
    assert out["off"]["max_abs_log10H"] == pytest.approx(0.07, rel=1e-10)


def test_spectrum_at_the_wrong_reference_shows():
    """H of the truth at tau (not tau / a(T_ref)): the T_ref convention matters."""
    frame = _spectrum_frame(0.0, 0.0)
    a_ref = float(SPEC.shift.a(T_REF))
    frame["H_MPa"] = truth_response.cumulative_spectrum(SPEC, frame["tau_s"].to_numpy())
    out = evaluation.spectrum_vs_truth(SPEC, frame, T_REF)
    assert out["exact"]["max_abs_log10H"] > 0.005, a_ref


def test_sweep_errors_of_a_known_size():
    T_sweep = np.arange(40.0, 172.01, 0.5)
    E1, E2 = truth_response.dynamic_moduli(SPEC, 2 * np.pi, T_sweep)
    tan = E2 / E1
    shifted = np.interp(T_sweep - 3.0, T_sweep, tan)  # the tan d curve moved 3 degC up
    frame = pd.DataFrame({"temperature_C": T_sweep, "storage_MPa": 1.04 * E1, "tan_delta": shifted})
    out = evaluation.sweep_vs_truth(SPEC, frame, 1.0)
    assert out["storage_max_rel_error"] == pytest.approx(0.04, rel=1e-10)
    assert out["storage_rms_rel_error"] == pytest.approx(0.04, rel=1e-10)
    assert out["predicted_tan_delta_peak_C"] - out["truth_tan_delta_peak_C"] == pytest.approx(
        3.0, abs=0.05
    )
    exact = evaluation.sweep_vs_truth(
        SPEC,
        pd.DataFrame({"temperature_C": T_sweep, "storage_MPa": E1, "tan_delta": tan}),
        1.0,
    )
    assert exact["storage_max_rel_error"] < 1e-12
    assert exact["predicted_tan_delta_peak_C"] == exact["truth_tan_delta_peak_C"]


def test_a_truth_tan_delta_without_an_interior_peak_is_flagged():
    T_sweep = np.arange(40.0, 172.01, 0.5)
    E1, E2 = truth_response.dynamic_moduli(SPEC, 2 * np.pi, T_sweep)
    frame = pd.DataFrame({"temperature_C": T_sweep, "storage_MPa": E1, "tan_delta": E2 / E1})
    assert not evaluation.sweep_vs_truth(SPEC, frame, 1.0)["truth_tan_delta_peak_at_sweep_edge"]
    rising = frame[frame["temperature_C"] <= 95.0]  # below the ~107 degC peak: tan d rises
    assert evaluation.sweep_vs_truth(SPEC, rising, 1.0)["truth_tan_delta_peak_at_sweep_edge"]
