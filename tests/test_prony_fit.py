"""Tests of the least-squares Prony route (prony_fit, least_squares_grid, n_choice) against exact
series, an independent optimiser, and the staircase on the shipped virtual specimens."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from smpvisco.core.errors import InputError
from smpvisco.identification import least_squares_grid as lsg
from smpvisco.identification import n_choice as nc
from smpvisco.identification import prony as pr
from smpvisco.identification import prony_fit as pf
from smpvisco.identification import staircase as st
from smpvisco.identification.shift.function import ShiftFunction

ROOT = Path(__file__).resolve().parents[1]
SHIFT = ShiftFunction.polynomial([0.0])


def _curve(tau, E, E_eq, log10_t):
    t = 10.0**log10_t
    return np.log10(E_eq + np.exp(-t[:, None] / np.asarray(tau)[None, :]) @ np.asarray(E))


def test_exact_series_on_the_grid_is_recovered():
    log10_t = np.linspace(-3.0, 5.0, 161)
    tau = lsg.prony_grid(log10_t, 9, 0.0)
    E = np.array([2.0, 0.0, 5.0, 11.0, 30.0, 0.0, 70.0, 150.0, 40.0])
    fit = lsg.fit_on_grid(log10_t, _curve(tau, E, 0.5, log10_t), tau)
    # exact data on the grid: the NNLS Gauss-Newton reaches the zero residual (round-off)
    assert fit.rms_log10E < 1e-10
    np.testing.assert_allclose(fit.E, E, atol=1e-7 * E.max())
    assert fit.E_eq == pytest.approx(0.5, rel=1e-8)


def test_grid_fit_is_the_log_space_optimum():
    """Independent route: bounded least_squares directly on the log10 residuals."""
    rng = np.random.default_rng(3)
    log10_t = np.linspace(-2.0, 4.0, 121)
    true_tau = 10.0 ** np.array([3.3, 1.7, 0.4, -1.2])
    data = _curve(true_tau, [3.0, 10.0, 40.0, 100.0], 1.0, log10_t)
    data += rng.normal(0.0, 0.003, data.size)
    tau = lsg.prony_grid(log10_t, 7, 0.0)
    fit = lsg.fit_on_grid(log10_t, data, tau)
    t = 10.0**log10_t
    A = np.column_stack([np.ones_like(t), np.exp(-t[:, None] / tau[None, :])])

    def residual(x):
        return np.log10(A @ x) - data

    x0 = np.full(tau.size + 1, 10.0)
    ref = least_squares(residual, x0, bounds=(0.0, np.inf), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    rms_ref = float(np.sqrt(np.mean(ref.fun**2)))
    # both solve the same convex-in-practice problem: optimum RMS equal to 1e-6 relative
    assert fit.rms_log10E == pytest.approx(rms_ref, rel=1e-6)


def test_refined_times_recover_an_off_grid_series():
    log10_t = np.linspace(-2.0, 4.0, 121)
    true_tau = 10.0 ** np.array([3.3, 1.7, 0.4, -1.2])
    data = _curve(true_tau, [3.0, 10.0, 40.0, 100.0], 1.0, log10_t)
    grid = lsg.fit_on_grid(log10_t, data, lsg.prony_grid(log10_t, 5, 0.0))
    refined = lsg.refine_times(log10_t, data, grid)
    assert grid.rms_log10E > 1e-3  # the grid cannot represent the off-grid times
    # exact data: the freed times reach the data (optimiser tolerance, 1e-6 decades)
    assert refined.rms_log10E < 1e-6
    assert np.all(np.diff(refined.tau) < 0)


def test_auto_takes_the_smallest_n_that_meets_the_target():
    log10_t = np.linspace(-3.0, 5.0, 161)
    spectrum_tau = 10.0 ** np.linspace(-3.5, 4.5, 60)
    data = _curve(spectrum_tau, np.full(60, 2.0), 0.5, log10_t)  # a broad smooth spectrum
    auto = nc.AutoTerms(target_rms_log10E=0.002)
    n, curve = nc.choose_n_terms(log10_t, data, auto)
    rms = dict(curve)
    assert rms[n] <= 0.002 and rms[n - 1] > 0.002
    fit = pf.least_squares_prony(log10_t, data, SHIFT, 20.0, n_terms="auto", auto=auto)
    assert fit.criterion == "target" and fit.n_terms_grid == n
    assert pr.fit_error(fit.series, log10_t, data)["rms_log10E"] <= 0.002


def test_card_is_consistent_and_bad_input_refused():
    log10_t = np.linspace(-2.0, 4.0, 121)
    data = _curve(10.0 ** np.array([2.0, 0.0]), [10.0, 100.0], 1.0, log10_t)
    fit = pf.least_squares_prony(log10_t, data, SHIFT, 20.0, n_terms=7, nu_rubbery=0.49)
    s = fit.series
    assert s.E_glassy == pytest.approx(s.E_eq + s.E.sum())
    assert s.G_eq == pytest.approx(s.E_eq / (2 * 1.49))
    assert np.all(s.E > 0)
    pr.PronySeries.from_dict(s.to_dict())  # a valid card
    held = pf.least_squares_prony(log10_t, data, SHIFT, 20.0, n_terms=7, E_eq=0.9, refine_tau=True)
    assert held.series.E_eq == 0.9  # the rule's value, not refitted
    with pytest.raises(InputError, match="n_terms"):
        pf.least_squares_prony(log10_t, data, SHIFT, 20.0, n_terms=1)
    with pytest.raises(InputError, match="criterion"):
        nc.AutoTerms.from_mapping({"criterion": "aicc"})
    rising = -data  # a modulus that rises with time: no positive equilibrium modulus fits it
    with pytest.raises(InputError, match="equilibrium"):
        pf.least_squares_prony(log10_t, rising + 3.0, SHIFT, 20.0, n_terms=5)


@pytest.fixture(scope="module")
def shipped_master_curves():
    """Master curves of both shipped virtual specimens, as the workflow builds them."""
    from smpvisco.identification.dataset import load_dataset
    from smpvisco.identification.shift.time_domain import shift_segments

    out = {}
    specimens = (("virtual_nafion", 160.0, "polynomial"), ("virtual_wlf", 117.5, "best"))
    for name, T_ref, fit in specimens:
        frame, _ = load_dataset(ROOT / "data" / "raw" / name / "relaxation")
        res = shift_segments(frame, T_ref=T_ref, selected_fit=fit)
        m = res.master_curve
        out[name] = (m["log10_t_reduced"].to_numpy(), m["log10_E"].to_numpy(), res, T_ref)
    return out


STAIRCASE = {  # the staircase settings of config.yaml / tests/config.virtual_wlf.yaml
    "virtual_nafion": {},
    "virtual_wlf": {"spectrum_route": "nnls", "nu_rubbery": 0.49, "nu_glassy": 0.33},
}


@pytest.mark.parametrize("name", ["virtual_nafion", "virtual_wlf"])
def test_least_squares_beats_the_staircase_on_the_shipped_specimens(shipped_master_curves, name):
    log10_t, log10_E, res, T_ref = shipped_master_curves[name]
    shift = res.shift_function

    def staircase(n):
        return st.prony_from_master_curve(
            log10_t, log10_E, shift, T_ref, n_terms=n, **STAIRCASE[name]
        ).series

    table = nc.rms_versus_n(log10_t, log10_E, nc.n_range(log10_t), staircase=staircase)
    both = table.dropna()
    # same tau grid, and the staircase's moduli are a feasible point of the NNLS problem:
    # the least-squares optimum can never be worse (1e-9: round-off)
    assert np.all(both.rms_log10E_least_squares <= both.rms_log10E_staircase + 1e-9)
    # target of the issue: RMS log10 E <= 0.004 at one term per decade (tau freed)
    n = int(np.ceil(np.ptp(log10_t)))
    fit = pf.least_squares_prony(log10_t, log10_E, shift, T_ref, n_terms=n, refine_tau=True)
    assert pr.fit_error(fit.series, log10_t, log10_E)["rms_log10E"] <= 0.004


def test_staircase_by_terms_gives_the_cards_of_prony_from_config(shipped_master_curves):
    """The spectrum shared between N (staircase_by_terms) changes no card: each N's card
    equals the one prony_from_config builds alone, to the last bit."""
    log10_t, log10_E, res, T_ref = shipped_master_curves["virtual_nafion"]
    prony = {"E_eq_rule": "min_measured", "E_glassy_rule": "max_measured"}
    spectrum = {
        "polynomial_order": 7,
        "grid_points_per_decade": 50,
        "ss_method": "paper",
        "nnls_points_per_decade": 4.0,
    }
    card = st.staircase_by_terms(log10_t, log10_E, res.shift_function, T_ref, prony, spectrum)
    for n in (28, 5, 40):
        alone = st.prony_from_config(
            log10_t, log10_E, res.shift_function, T_ref, {**prony, "n_terms": n}, spectrum
        )
        assert card(n).series.to_dict() == alone.series.to_dict()


def test_rms_versus_n_takes_known_fits_and_refits_the_rest(shipped_master_curves):
    log10_t, log10_E, _, _ = shipped_master_curves["virtual_nafion"]
    full = nc.rms_versus_n(log10_t, log10_E, range(2, 9))
    known = {3: 0.125, 4: 0.25}  # not real fits: they must be taken as given
    table = nc.rms_versus_n(log10_t, log10_E, range(2, 9), known=known)
    by_n = dict(zip(table.n_terms, table.rms_log10E_least_squares, strict=True))
    assert by_n[3] == 0.125 and by_n[4] == 0.25
    others = table.n_terms.isin([2, 5, 6, 7, 8])
    assert list(table.rms_log10E_least_squares[others]) == list(
        full.rms_log10E_least_squares[others]
    )
