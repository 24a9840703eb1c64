"""The shift law's model-form error in the sweep bands
(smpvisco.analysis.uncertainty.shift_law_bands): sensitivities against eq. 11 differentiated by
hand, and the widening in quadrature by hand."""

import math

import numpy as np
import pytest
from scipy.stats import norm

from smpvisco.analysis.uncertainty.replicate_predictions import PredictionGrid
from smpvisco.analysis.uncertainty.shift_law_bands import sensitivities, with_shift_law_bands
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.shift.function import ShiftFunction

SHIFT = ShiftFunction.polynomial([-0.2, 32.0])  # log10 a = -0.2 (T - 160)
TAU, E1, E_EQ = 0.1, 100.0, 2.0
CARD = PronySeries(
    T_ref=160.0,
    shift=SHIFT,
    tau=np.array([TAU]),
    E=np.array([E1]),
    G=np.array([E1 / 2.7]),
    E_eq=E_EQ,
    G_eq=E_EQ / 3,
    E_glassy=E_EQ + E1,
    E_neq=E1,
    kappa=E1 / 0.9,
    nu_r=0.5,
    nu_g=0.35,
)
GRID = PredictionGrid(
    log10_t=np.zeros(1),
    temperatures_C=np.linspace(150.0, 170.0, 11),
    frequency_hz=1.0,
    cell_average=False,
)


def _record(sigma):
    return {
        "selected": "polynomial",
        "selected_model_form_sigma": sigma,
        "akaike_weights": {"polynomial": 1.0},
        "birge_factor": 1.0,
        "model_form_dominates": True,
    }


def test_sensitivity_of_the_storage_modulus_is_eq_11_differentiated():
    # one term: E' = E_eq + E1 x / (1 + x), x = (omega tau a)^2, so
    # dE'/dlog10 a = E1 2 ln10 x / (1 + x)^2
    omega = 2 * math.pi * GRID.frequency_hz
    x = (omega * TAU * 10.0 ** SHIFT.log10a(GRID.temperatures_C)) ** 2
    expected = E1 * 2 * math.log(10) * x / (1 + x) ** 2
    # central difference over h = 0.01 decades of a function of x = exp(2 ln10 log10 omega):
    # relative error ~ (2 h ln10)^2 / 6 = 3.5e-4 times a shape factor of order one
    np.testing.assert_allclose(sensitivities(CARD, GRID)["storage_MPa"], expected, rtol=1e-3)


def test_bands_widen_in_quadrature_by_the_law_sigma():
    n = GRID.temperatures_C.size
    entry = {"median": [1.0] * n, "lo_90": [0.9] * n, "hi_90": [1.2] * n}
    result = {"levels": [0.9], "log10_aT_fit": dict(entry)}
    fit = {"polynomial": SHIFT.to_dict(), "model_form": _record(0.2)}
    with_shift_law_bands(result, CARD, fit, GRID)
    z = norm.ppf(0.95)
    band = result["log10_aT_fit"]
    assert band["total_lo_90"] == pytest.approx([1.0 - math.hypot(0.1, z * 0.2)] * n)
    assert band["total_hi_90"] == pytest.approx([1.0 + math.hypot(0.2, z * 0.2)] * n)
    assert result["shift_law"]["max_law_sigma"] == pytest.approx(0.2)


def test_an_exact_law_leaves_the_bands_alone():
    n = GRID.temperatures_C.size
    entry = {"median": [1.0] * n, "lo_90": [0.9] * n, "hi_90": [1.2] * n}
    result = {"levels": [0.9], "log10_aT_fit": dict(entry)}
    with_shift_law_bands(
        result, CARD, {"polynomial": SHIFT.to_dict(), "model_form": _record(0.0)}, GRID
    )
    assert result["log10_aT_fit"] == entry  # no total band where nothing widens it
    assert result["shift_law"]["max_law_sigma"] == 0.0


def test_a_sweep_temperature_moves_by_the_law_error_over_its_slope():
    # log10 a = -0.2 (T - 160): a law error of 0.2 decades moves a feature by 1 degC
    result = {
        "levels": [0.9],
        "scalar:tan_delta_peak_C": {"median": [158.0], "lo_90": [157.5], "hi_90": [158.5]},
    }
    fit = {"polynomial": SHIFT.to_dict(), "model_form": _record(0.2)}
    with_shift_law_bands(result, CARD, fit, GRID)
    entry = result["scalar:tan_delta_peak_C"]
    assert entry["shift_law_error"] == pytest.approx([1.0])
    half = math.hypot(0.5, norm.ppf(0.95) * 1.0)
    assert entry["total_lo_90"] == pytest.approx([158.0 - half])
    assert entry["total_hi_90"] == pytest.approx([158.0 + half])
