import numpy as np
import pytest

from smpvisco.identification.shift import ShiftFunction


def test_polynomial_matches_direct_evaluation():
    shift = ShiftFunction.polynomial((2.0e-6, -1.0e-3, 0.5, -3.0))
    T = np.array([20.0, 85.0, 160.0])
    expected = 2.0e-6 * T**3 - 1.0e-3 * T**2 + 0.5 * T - 3.0
    np.testing.assert_allclose(shift.log10a(T), expected, rtol=1e-14)


def test_wlf_is_zero_at_reference_and_matches_formula():
    shift = ShiftFunction.wlf(C1=17.44, C2=51.6, T_ref=100.0)
    assert shift.log10a(100.0) == 0.0
    T = 130.0
    assert shift.log10a(T) == pytest.approx(-17.44 * 30.0 / (51.6 + 30.0), rel=1e-14)


@pytest.mark.parametrize(
    "shift",
    [ShiftFunction.polynomial((1e-5, -2e-3, -0.1, 12.0)), ShiftFunction.wlf(12.0, 70.0, 110.0)],
)
def test_derivative_against_central_difference(shift):
    # Central difference error ~ h^2 * f''' ~ 1e-6 relative for h = 1e-3 degC.
    T = np.linspace(60.0, 180.0, 7)
    h = 1e-3
    numeric = (shift.log10a(T + h) - shift.log10a(T - h)) / (2 * h)
    np.testing.assert_allclose(shift.dlog10a_dT(T), numeric, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize(
    "shift",
    [ShiftFunction.polynomial((1.0, 2.0)), ShiftFunction.wlf(10.0, 50.0, 120.0)],
)
def test_dict_round_trip(shift):
    assert ShiftFunction.from_dict(shift.to_dict()) == shift


def test_wlf_refuses_its_singularity():
    shift = ShiftFunction.wlf(10.0, 50.0, 120.0)
    with pytest.raises(ValueError, match="singularity"):
        shift.log10a(60.0)


def test_unknown_kind_is_rejected():
    with pytest.raises(ValueError, match="unknown"):
        ShiftFunction.from_dict({"kind": "arrhenius"})
