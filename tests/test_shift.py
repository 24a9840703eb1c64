import numpy as np
import pandas as pd
import pytest

from smpvisco.identification.shift.function import GAS_CONSTANT, ShiftFunction
from smpvisco.identification.shift.given import fit_given_factors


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
    [
        ShiftFunction.polynomial((1e-5, -2e-3, -0.1, 12.0)),
        ShiftFunction.wlf(12.0, 70.0, 110.0),
        ShiftFunction.arrhenius(250e3, 110.0),
    ],
)
def test_derivative_against_central_difference(shift):
    # Central difference error ~ h^2 * f''' ~ 1e-6 relative for h = 1e-3 degC.
    T = np.linspace(60.0, 180.0, 7)
    h = 1e-3
    numeric = (shift.log10a(T + h) - shift.log10a(T - h)) / (2 * h)
    np.testing.assert_allclose(shift.dlog10a_dT(T), numeric, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize(
    "shift",
    [
        ShiftFunction.polynomial((1.0, 2.0)),
        ShiftFunction.wlf(10.0, 50.0, 120.0),
        ShiftFunction.arrhenius(1.5e5, 60.0),
    ],
)
def test_dict_round_trip(shift):
    assert ShiftFunction.from_dict(shift.to_dict()) == shift


def test_wlf_refuses_its_singularity():
    shift = ShiftFunction.wlf(10.0, 50.0, 120.0)
    with pytest.raises(ValueError, match="singularity"):
        shift.log10a(60.0)


def test_unknown_kind_is_rejected():
    with pytest.raises(ValueError, match="unknown"):
        ShiftFunction.from_dict({"kind": "vogel_fulcher"})


def test_arrhenius_is_zero_at_reference_and_matches_formula():
    shift = ShiftFunction.arrhenius(Ea=200e3, T_ref=100.0)
    assert shift.log10a(100.0) == 0.0
    expected = 200e3 / (GAS_CONSTANT * np.log(10.0)) * (1.0 / 333.15 - 1.0 / 373.15)
    assert shift.log10a(60.0) == pytest.approx(expected, rel=1e-14)
    # the identity behind the nesting below: WLF with C2 = T_ref in kelvin is Arrhenius
    wlf = ShiftFunction.wlf(200e3 / (GAS_CONSTANT * np.log(10.0) * 373.15), 373.15, 100.0)
    T = np.linspace(20.0, 200.0, 10)
    np.testing.assert_allclose(wlf.log10a(T), shift.log10a(T), rtol=1e-12, atol=1e-12)


def test_arrhenius_refuses_absolute_zero():
    with pytest.raises(ValueError, match="absolute zero"):
        ShiftFunction.arrhenius(1e5, 20.0).log10a(-300.0)
    with pytest.raises(ValueError, match="above 0 K"):
        ShiftFunction.arrhenius(1e5, -300.0)


# Shift-law selection on synthetic factors.  The temperatures and the reported sigma are
# those of the shipped virtual Nafion run (26 segments 40-190 degC, T_ref = 160 degC,
# log10_aT_std of results/mastercurve/shift_factors.csv; 0 at the reference segment).
T_GRID = np.arange(40.0, 191.0, 6.0)
SIGMA = np.array(
    [0.0185, 0.011, 0.0086, 0.0066, 0.0057, 0.0052, 0.0046, 0.0042, 0.0039, 0.0038, 0.0035,
     0.003, 0.0023, 0.0018, 0.0014, 0.001, 0.0008, 0.0007, 0.0005, 0.0003, 0.0, 0.0003,
     0.0004, 0.0005, 0.0006, 0.0008]
)  # fmt: skip
LAWS = {
    "polynomial": ShiftFunction.polynomial([2.76e-6, -4.78e-4, -0.171, 28.2]),  # eq. 10
    "wlf": ShiftFunction.wlf(17.44, 160.0, 160.0),
    "arrhenius": ShiftFunction.arrhenius(250e3, 160.0),
}


def _parameters(function):
    if function.kind == "polynomial":
        return np.array(function.coefficients)
    return np.array([function.C1, function.C2] if function.kind == "wlf" else [function.Ea])


def _rebuild(kind, p):
    if kind == "polynomial":
        return ShiftFunction.polynomial(p)
    return ShiftFunction.wlf(*p, 160.0) if kind == "wlf" else ShiftFunction.arrhenius(p[0], 160.0)


def _standard_errors(truth, weights):
    """Linearised standard errors of the law's parameters (J^T W^2 J)^-1 at the truth."""
    p0 = _parameters(truth)
    columns = []
    for k in range(p0.size):
        h = 1e-6 * max(abs(p0[k]), 1e-12)
        up, down = p0.copy(), p0.copy()
        up[k] += h
        down[k] -= h
        columns.append(
            (_rebuild(truth.kind, up).log10a(T_GRID) - _rebuild(truth.kind, down).log10a(T_GRID))
            / (2 * h)
        )
    J = np.column_stack(columns) * weights[:, None]
    return np.sqrt(np.diag(np.linalg.inv(J.T @ J)))


def _factors(law, seed):
    truth = LAWS[law]
    rng = np.random.default_rng(seed)
    y = truth.log10a(T_GRID) + SIGMA * rng.standard_normal(T_GRID.size)
    return pd.DataFrame(
        {"segment": range(T_GRID.size), "temperature_C": T_GRID, "log10_aT": y,
         "log10_aT_std": SIGMA}
    )  # fmt: skip


@pytest.mark.parametrize("law", sorted(LAWS))
def test_best_picks_the_generating_law_and_recovers_its_parameters(law):
    truth = LAWS[law]
    fit = fit_given_factors(_factors(law, seed=0), 160.0, 3, "best")
    assert fit["selected"] == law
    # the three generating laws and the two laws across T_g are all candidates
    assert set(fit["selection"]["candidates"]) == {*LAWS, "piecewise", "table"}
    assert fit["selection"]["candidates"][law]["delta_aicc"] == 0.0
    # The fit weights of the workflow: 1/sqrt(sigma^2 + (0.1 median sigma)^2).
    weights = 1.0 / np.sqrt(SIGMA**2 + (0.1 * np.median(SIGMA[SIGMA > 0])) ** 2)
    recovered = _parameters(ShiftFunction.from_dict(fit[law]))
    # 4 linearised standard errors: a 1-in-15,000 miss for a Gaussian estimate
    np.testing.assert_array_less(
        np.abs(recovered - _parameters(truth)), 4.0 * _standard_errors(truth, weights)
    )


@pytest.mark.parametrize("law, at_least", [("polynomial", 50), ("wlf", 50), ("arrhenius", 47)])
def test_best_over_noise_seeds(law, at_least):
    """Over 50 noise draws at the reported sigma the generating law wins every time, except
    Arrhenius: it is WLF with C2 = T_ref + 273.15 K (test above), so the nested 2-parameter
    WLF wins whenever the noise lowers chi^2 by more than the AICc penalty of one parameter
    plus the parsimony margin of 2 (shift.laws.PARSIMONY_AICC; chi^2 with one degree of freedom
    above ~4.6: 3 %; measured 49 of 50 among the three smooth laws; with the laws across T_g
    47 of 50: 2 draws give the piecewise law a lead of more than laws_tg.CHANGE_POINT_AICC).
    The law chosen instead agrees with the truth within 3 x the largest sigma."""
    picks = 0
    for seed in range(50):
        fit = fit_given_factors(_factors(law, seed), 160.0, 3, "best")
        picks += fit["selected"] == law
        chosen = ShiftFunction.from_dict(fit[fit["selected"]])
        gap = np.max(np.abs(chosen.log10a(T_GRID) - LAWS[law].log10a(T_GRID)))
        assert gap <= 3.0 * SIGMA.max(), (seed, fit["selected"], gap)
    assert picks >= at_least
