"""Shift laws across T_g: the piecewise Arrhenius/WLF law, the monotone table, degeneracy."""

from __future__ import annotations

import numpy as np
import pytest

from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.shift.function_tg import MonotoneTableLaw, PiecewiseLaw
from smpvisco.identification.shift.laws import fit_wlf_shift
from smpvisco.identification.shift.laws_tg import (
    fit_piecewise_shift,
    fit_table_shift,
    isotonic_decreasing,
    wlf_degeneracy,
)

# A thermoset-like kinked law: 22 isotherms 0-105 degC (a thermoset measured across its
# glass transition), T_g = 52.3 degC between two isotherms, T_ref = 40 degC on the glassy side.
KINKED = PiecewiseLaw(T_g=52.3, Ea=250e3, C1=12.0, C2=70.0, T_ref=40.0)
T_DATA = np.arange(0.0, 106.0, 5.0)


def test_piecewise_is_continuous_at_tg_and_zero_at_tref():
    eps = 1e-9
    below, above = KINKED.log10a([KINKED.T_g - eps, KINKED.T_g + eps])
    # both branches are 0 at T_g before the common offset: the jump is O(eps * slope)
    assert abs(above - below) < 1e-7
    assert KINKED.log10a(KINKED.T_ref) == pytest.approx(0.0, abs=1e-15)
    # the slope does jump: Arrhenius at 52.3 degC against WLF's -C1/C2
    slopes = KINKED.dlog10a_dT([KINKED.T_g - eps, KINKED.T_g + eps])
    assert slopes[1] == pytest.approx(-12.0 / 70.0, rel=1e-9)
    arrhenius = -250e3 / (8.314462618 * np.log(10.0) * (52.3 + 273.15) ** 2)
    assert slopes[0] == pytest.approx(arrhenius, rel=1e-9)  # -0.123 against -0.171


def test_piecewise_derivative_matches_finite_difference():
    T = np.array([10.0, 30.0, 60.0, 90.0])
    h = 1e-5
    fd = (KINKED.log10a(T + h) - KINKED.log10a(T - h)) / (2 * h)
    # central difference error O(h^2 f''') ~ 1e-10 for these smooth branches
    np.testing.assert_allclose(KINKED.dlog10a_dT(T), fd, rtol=1e-7)


def test_piecewise_fit_recovers_a_known_kinked_law_exactly():
    y = KINKED.log10a(T_DATA)
    fit = fit_piecewise_shift(T_DATA, y, None, T_ref=40.0)
    law = fit.function
    # noise-free factors: the profile over T_g has its zero at the true T_g; the bounded
    # scalar search converges to ~1e-6 degC, and Ea, C1, C2 follow to ~1e-5 relative
    assert law.T_g == pytest.approx(52.3, abs=1e-3)
    assert law.Ea == pytest.approx(250e3, rel=1e-4)
    assert law.C1 == pytest.approx(12.0, rel=1e-4)
    assert law.C2 == pytest.approx(70.0, rel=1e-4)
    assert fit.rms_log10a < 1e-5
    assert fit.n_parameters == 4


def test_piecewise_fit_with_given_tg_has_three_parameters():
    y = KINKED.log10a(T_DATA)
    fit = fit_piecewise_shift(T_DATA, y, None, T_ref=40.0, T_g=52.3)
    assert fit.n_parameters == 3
    assert fit.function.C1 == pytest.approx(12.0, rel=1e-6)
    assert fit.rms_log10a < 1e-8


def test_piecewise_beats_wlf_and_cubic_on_kinked_factors():
    from smpvisco.identification.shift.laws import fit_polynomial_shift

    rng = np.random.default_rng(3)
    y = KINKED.log10a(T_DATA) + rng.normal(0.0, 0.03, T_DATA.size)
    w = np.full(T_DATA.size, 1 / 0.03)
    piecewise = fit_piecewise_shift(T_DATA, y, w, T_ref=40.0)
    cubic = fit_polynomial_shift(T_DATA, y, w, 3)
    assert piecewise.rms_log10a < 0.05  # about the noise
    assert cubic.rms_log10a > 2 * piecewise.rms_log10a
    assert piecewise.aicc < cubic.aicc - 10


def test_laws_round_trip_through_dicts():
    again = PiecewiseLaw.from_dict(KINKED.to_dict())
    np.testing.assert_array_equal(again.log10a(T_DATA), KINKED.log10a(T_DATA))
    table = MonotoneTableLaw((0.0, 10.0, 20.0), (3.0, 1.0, -2.0), 10.0)
    again = MonotoneTableLaw.from_dict(table.to_dict())
    np.testing.assert_array_equal(again.log10a(T_DATA), table.log10a(T_DATA))


def test_table_law_is_monotone_and_passes_through_monotone_factors():
    T = np.array([0.0, 10.0, 20.0, 35.0, 50.0])
    y = np.array([6.0, 3.5, 0.0, -2.0, -2.5])
    fit = fit_table_shift(T, y, None, T_ref=20.0)
    np.testing.assert_allclose(fit.function.log10a(T), y, atol=1e-12)
    dense = np.linspace(-20.0, 70.0, 2001)
    assert np.all(np.diff(fit.function.log10a(dense)) <= 1e-12)
    assert np.all(fit.function.dlog10a_dT(dense) <= 1e-12)
    # infinite AICc (as many parameters as factors): never picked by "best"
    assert not np.isfinite(fit.aicc)


def test_table_law_pools_factors_that_rise_with_temperature():
    T = np.array([0.0, 10.0, 20.0, 30.0])
    y = np.array([2.0, 0.0, 0.4, -1.0])  # 0.0 -> 0.4 violates monotonicity
    fit = fit_table_shift(T, y, None, T_ref=0.0)
    values = fit.function.log10a(T)
    assert values[1] == pytest.approx(values[2])  # pooled to their mean
    assert values[2] - values[0] == pytest.approx(0.2 - 2.0)


def test_isotonic_regression_matches_brute_force_on_three_points():
    y, w = np.array([1.0, 2.0, 0.0]), np.array([1.0, 3.0, 1.0])
    # the first two pool to (1 + 6) / 4 = 1.75, which stays above 0
    np.testing.assert_allclose(isotonic_decreasing(y, w), [1.75, 1.75, 0.0])


def test_wlf_on_a_straight_line_is_degenerate():
    # Factors on a straight line: the WLF fit runs off along C1/C2 = const (a real
    # thermoset: C1 = 1.6e15, C2 = 6.8e15)
    T = np.linspace(0.0, 105.0, 22)
    y = -0.1 * (T - 50.0)
    fit = fit_wlf_shift(T, y, None, T_ref=50.0)
    assert wlf_degeneracy(fit.function, T, y) is not None
    huge = ShiftFunction.wlf(1.6e15, 6.8e15, 50.0)
    assert "degenerate WLF" in wlf_degeneracy(huge, T, y)


def test_wlf_on_wlf_factors_is_not_degenerate():
    T = np.linspace(60.0, 140.0, 17)
    true = ShiftFunction.wlf(17.44, 51.6, 80.0)
    rng = np.random.default_rng(0)
    y = true.log10a(T) + rng.normal(0, 0.02, T.size)
    fit = fit_wlf_shift(T, y, np.full(T.size, 50.0), T_ref=80.0)
    assert wlf_degeneracy(fit.function, T, y, np.full(T.size, 50.0)) is None
    assert wlf_degeneracy(ShiftFunction.arrhenius(1e5, 80.0), T, y) is None


def test_best_on_kinked_factors_is_piecewise_and_degenerate_wlf_is_left_out():
    from smpvisco.identification.shift.candidates import fit_shift_laws
    from smpvisco.identification.shift.laws import select_law, selection_record

    rng = np.random.default_rng(11)
    y = KINKED.log10a(T_DATA) + rng.normal(0.0, 0.03, T_DATA.size)
    w = np.full(T_DATA.size, 1 / 0.03)
    fits, _ = fit_shift_laws(T_DATA, y, w, T_ref=40.0)
    assert set(fits) == {"polynomial", "wlf", "arrhenius", "piecewise", "table"}
    assert select_law(fits, "best") == "piecewise"
    # straight-line factors: WLF degenerates, is marked and left out of best
    line = -0.1 * (T_DATA - 40.0)
    fits, _ = fit_shift_laws(T_DATA, line, None, T_ref=40.0)
    assert fits["wlf"].degenerate is not None
    chosen = select_law(fits, "best")
    assert chosen not in ("wlf", "table")
    assert "wlf" in selection_record(fits, "best", chosen)["degenerate"]
    # a given T_g: three parameters
    fits, _ = fit_shift_laws(T_DATA, KINKED.log10a(T_DATA), None, T_ref=40.0, T_g=52.3)
    assert fits["piecewise"].n_parameters == 3


@pytest.mark.parametrize("T_g", [33.0, 52.3, 71.0])
def test_projected_fit_at_a_fixed_tg_is_the_bounded_least_squares_optimum(T_g):
    """At a fixed T_g the variable projection (Ea, C1 solved for each C2, C2 scanned)
    reaches the optimum a general bounded least-squares solver (scipy's trust-region
    reflective, tight tolerances, from the universal WLF constants) reaches: parameters to
    1e-6 relative (the parabola's vertex puts log C2 to ~1e-9; the solver's tolerance is
    1e-14), the weighted RSS no larger than the solver's beyond round-off."""
    from scipy.optimize import least_squares

    from smpvisco.identification.shift.laws_tg import _piecewise_at

    rng = np.random.default_rng(3)
    y = KINKED.log10a(T_DATA) + rng.normal(0.0, 0.02, T_DATA.size)
    w = np.full(T_DATA.size, 1.0 / 0.02)
    params, rss = _piecewise_at(T_DATA, y, w, 40.0, T_g)

    def residual(p):
        law = PiecewiseLaw(T_g=T_g, Ea=p[0] * 1e5, C1=p[1] * 10.0, C2=p[2] * 50.0, T_ref=40.0)
        return w * (law.log10a(T_DATA) - y)

    sol = least_squares(
        residual, [1.0, 1.744, 1.032], bounds=([0, 0, 2e-8], np.inf), xtol=1e-14, ftol=1e-14
    )
    np.testing.assert_allclose(params, sol.x * [1e5, 10.0, 50.0], rtol=1e-6)
    assert rss <= float(sol.fun @ sol.fun) * (1.0 + 1e-9)


def test_nonnegative_pair_matches_nnls_inside_and_on_the_bounds():
    """The two-column non-negative least squares of the projection against scipy's NNLS,
    on problems whose optimum is interior, on the Ea = 0 bound and on the C1 = 0 bound."""
    from scipy.optimize import nnls

    from smpvisco.identification.shift.laws_tg import _nonnegative_pair

    rng = np.random.default_rng(7)
    A = rng.normal(size=12)
    for B, Y in (
        (rng.normal(size=12), 2.0 * A + 3.0 * rng.normal(size=12)),
        (A + 0.3 * rng.normal(size=12), -2.0 * A),  # both negative unconstrained: an edge
        (rng.normal(size=12), -A + 0.1 * rng.normal(size=12)),
    ):
        Ea, C1, rss = _nonnegative_pair(A, B, Y)
        x, norm = nnls(np.column_stack([A, B]), Y)
        np.testing.assert_allclose([Ea, C1], x, atol=1e-12)
        assert rss == pytest.approx(norm**2, rel=1e-10)
