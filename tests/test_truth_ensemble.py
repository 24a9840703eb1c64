"""Tests of the perturbed truths' shift laws (smpvisco.synthetic.truth_ensemble): the
piecewise law of the virtual kinked specimen, scaled about T_ref, against its analytic form."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from helpers.specimens import PERTURBATION

from smpvisco.identification.shift.function_tg import GAS_CONSTANT, KELVIN_OFFSET, PiecewiseLaw
from smpvisco.synthetic import truth_ensemble, truth_file

ROOT = Path(__file__).resolve().parents[1]
KINKED = ROOT / "data/reference/virtual_kinked.yaml"


def _slopes_at_kink(law) -> tuple[float, float]:
    """Analytic slopes of log10 a just below and just above T_g (per K)."""
    below = -law.Ea / (GAS_CONSTANT * math.log(10.0) * (law.T_g + KELVIN_OFFSET) ** 2)
    above = -law.C1 / law.C2
    return below, above


def test_a_scaled_piecewise_law_is_the_same_kink_with_the_span_scaled():
    # T_ref away from T_g, so that the offset at T_ref matters: log10 a is
    # f(T) - f(T_ref) with f the branch written relative to T_g
    law = PiecewiseLaw(T_g=85.0, Ea=2.0e5, C1=12.0, C2=50.0, T_ref=100.0)
    scaled = truth_ensemble._scaled_shift(law, 1.1, 100.0)
    assert scaled.kind == "piecewise"
    assert (scaled.T_g, scaled.C2, scaled.T_ref) == (85.0, 50.0, 100.0)
    assert (scaled.Ea, scaled.C1) == pytest.approx((2.2e5, 13.2), rel=1e-15)
    T = np.linspace(30.0, 140.0, 221)
    np.testing.assert_allclose(scaled.log10a(T), 1.1 * law.log10a(T), rtol=1e-13, atol=1e-13)
    # continuous at T_g, and the kink kept: the slope three times steeper above
    eps = 1e-7
    assert abs(scaled.log10a(85.0 - eps) - scaled.log10a(85.0 + eps)) < 1e-6
    below, above = _slopes_at_kink(scaled)
    assert float(scaled.dlog10a_dT(85.0 - 1e-9)) == pytest.approx(below, rel=1e-6)
    assert float(scaled.dlog10a_dT(85.0)) == pytest.approx(above, rel=1e-12)
    assert above / below == pytest.approx(np.divide(*_slopes_at_kink(law)[::-1]), rel=1e-12)


def test_the_kinked_truth_is_drawn_with_a_piecewise_law_and_its_kink_at_T_g():
    spec = truth_file.load_truth(KINKED)
    below, above = _slopes_at_kink(spec.shift)
    assert above / below == pytest.approx(3.0, rel=0.02)  # the truth file's kink: 2.95
    for k in range(3):
        drawn = truth_ensemble.perturbed_truth(spec, PERTURBATION, k).shift
        assert drawn.kind == "piecewise" and (drawn.T_g, drawn.C2) == (85.0, 50.0)
        assert drawn.C1 / spec.shift.C1 == pytest.approx(drawn.Ea / spec.shift.Ea, rel=1e-14)
        assert np.divide(*_slopes_at_kink(drawn)[::-1]) == pytest.approx(above / below, rel=1e-12)
    # without spread the law is the truth's
    still = dict.fromkeys(PERTURBATION, 0.0) | {"seed": 1}
    assert truth_ensemble.perturbed_truth(spec, still, 0).shift == spec.shift


def test_a_shift_law_it_cannot_scale_is_refused_not_replaced():
    from smpvisco.identification.shift.function_tg import MonotoneTableLaw

    table = MonotoneTableLaw((40.0, 80.0, 120.0), (4.0, 0.0, -3.0), 80.0)
    with pytest.raises(ValueError, match="cannot scale"):
        truth_ensemble._scaled_shift(table, 1.05, 80.0)
    spec = replace(truth_file.load_truth(KINKED), shift=table)
    with pytest.raises(ValueError, match="cannot scale"):
        truth_ensemble.perturbed_truth(
            spec,
            {"seed": 1, "shift_relative_sd": 0.05}
            | {
                k: 0.0
                for k in ("centre_sd_decades", "width_log_sd", "weight_log_sd", "E_inf_log_sd")
            },
            0,
        )
