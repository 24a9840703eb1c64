"""Tests of the paper's staircase (smpvisco.identification.staircase, eqs. 8-9), its negative-
modulus rule (negative_moduli) and the material card (prony), against independent forms."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.special import gamma, ndtr

from smpvisco.core.errors import InputError
from smpvisco.identification import negative_moduli as neg
from smpvisco.identification import prony as pr
from smpvisco.identification import spectrum as sp
from smpvisco.identification import staircase as st
from smpvisco.identification.shift.function import ShiftFunction

LN10 = np.log(10.0)
SHIFT = ShiftFunction.polynomial([2.76e-6, -4.78e-4, -0.171, 28.2])


class LogNormalH:
    """Closed-form cumulative spectrum (incl. E_eq) of h = A N(log10 tau; mu, sigma) per decade."""

    def __init__(self, A, mu, sigma, E_eq):
        self.A, self.mu, self.sigma, self.E_eq = A, mu, sigma, E_eq

    def H_at(self, tau):
        return self.E_eq + self.A * (1.0 - ndtr((np.log10(tau) - self.mu) / self.sigma))

    def h_per_ln(self, tau):
        z = (np.log10(tau) - self.mu) / self.sigma
        return self.A * np.exp(-0.5 * z * z) / (self.sigma * np.sqrt(2 * np.pi)) / LN10

    def E(self, t):
        """Eq. 4 by a dense trapezoid over 40 sigma (spectrally accurate for a Gaussian)."""
        lt = np.linspace(self.mu - 20 * self.sigma, self.mu + 20 * self.sigma, 8001)
        w = np.full(lt.size, lt[1] - lt[0])
        w[[0, -1]] *= 0.5
        z = (lt - self.mu) / self.sigma
        h = self.A * np.exp(-0.5 * z * z) / (self.sigma * np.sqrt(2 * np.pi))
        return self.E_eq + np.exp(-np.asarray(t)[..., None] / 10.0**lt) @ (h * w)


def _series(tau=(1e3, 1e0, 1e-3), E=(5.0, 20.0, 100.0), nu_r=0.5, nu_g=0.35, shift=SHIFT):
    return pr.PronySeries.from_tensile_moduli(
        T_ref=160.0, shift=shift, tau=tau, E=E, E_eq=0.3, nu_r=nu_r, nu_g=nu_g
    )


# --- eqs. 8 and 9 ------------------------------------------------------------------------


def test_relaxation_times_are_log_uniform_from_tau_max_down_to_tau_min():
    tau = st.relaxation_times(5e5, 5e-22, 28)
    assert tau[0] == 5e5 and tau[-1] == pytest.approx(5e-22, rel=1e-12)
    ratios = tau[1:] / tau[:-1]
    np.testing.assert_allclose(ratios, (5e-22 / 5e5) ** (1 / 27), rtol=1e-12)
    with pytest.raises(ValueError):
        st.relaxation_times(1.0, 2.0, 5)
    with pytest.raises(ValueError):
        st.relaxation_times(2.0, 1.0, 1)


def test_tau_bounds_follow_t_equals_two_tau_with_a_margin():
    assert st.tau_bounds(-21.0, 6.0) == pytest.approx((5e5, 5e-22))
    assert st.tau_bounds(-21.0, 6.0, margin_decades=1.0) == pytest.approx((5e6, 5e-23))


def test_staircase_sums_to_E_neq_and_E_glassy_and_telescopes():
    rng = np.random.default_rng(7)
    tau = st.relaxation_times(1e4, 1e-10, 15)
    E_eq, E_glassy = 0.4, 700.0
    # any H rising towards short tau from E_eq (values need not reach E_glassy)
    H = E_eq + np.cumsum(rng.uniform(0.0, 40.0, tau.size))
    E = st.staircase_moduli(H, tau, E_eq, E_glassy - E_eq)
    assert E.sum() == pytest.approx(E_glassy - E_eq, rel=1e-14)
    assert E_eq + E.sum() == pytest.approx(E_glassy, rel=1e-14)
    assert E[0] == pytest.approx(0.5 * (H[0] + H[1]) - E_eq)
    np.testing.assert_allclose(E[1:-1], 0.5 * (H[2:] - H[:-2]))
    # the telescoped last term
    assert E[-1] == pytest.approx(E_glassy - 0.5 * (H[-2] + H[-1]), rel=1e-12)
    # callable and array forms agree
    np.testing.assert_array_equal(
        st.staircase_moduli(
            lambda t: np.interp(-np.log(t), -np.log(tau), H), tau, E_eq, E_glassy - E_eq
        ),
        E,
    )
    with pytest.raises(ValueError, match="descending"):
        st.staircase_moduli(H, tau[::-1], E_eq, 1.0)


def test_interior_staircase_of_a_uniform_spectrum_is_h_times_the_log_spacing():
    # h per ln tau constant => H linear in ln tau => E_i = h * (ln tau_{i-1} - ln tau_{i+1})/2
    tau = st.relaxation_times(1e2, 1e-8, 11)
    h = 3.0
    H = 1.0 + h * (np.log(1e2) - np.log(tau))
    E = st.staircase_moduli(H, tau, 1.0, 500.0)
    np.testing.assert_allclose(E[1:-1], h * LN10, rtol=1e-12)


def test_prony_series_of_a_known_smooth_spectrum_reproduces_E_of_t():
    spec = LogNormalH(A=1000.0, mu=-5.0, sigma=3.5, E_eq=1.0)  # Nafion-like alpha width
    tau = st.relaxation_times(5e4, 5e-16, 21)  # one term per decade, span t = 1e-15..1e5
    series, negatives = st.build_series(
        spec, SHIFT, 160.0, tau, E_eq=1.0, E_glassy=1001.0, nu_r=0.5, nu_g=0.35
    )
    assert negatives == []
    t = np.logspace(-14, 4, 181)
    E = spec.E(t)
    d = np.log10(series.relaxation_modulus(t)) - np.log10(E)
    assert np.sqrt(np.mean(d**2)) < 0.02  # the brief's target for one term per decade
    # Where the error comes from, on the glassy half (t < 10^mu): eq. 9 gives each decade
    # cell's weight half to each end, i.e. replaces exp(-t/tau) by the mean of its values
    # at the cell ends: bias (D^2/12) d^2E/d(ln t)^2 / E in ln E, D = ln 10. On top, a
    # log-uniform sum ripples around the integral with relative amplitude
    # 2 |Gamma(2 pi i / D)| h/E (Poisson summation of the kernel exp(-e^y)).
    lt = np.linspace(spec.mu - 20 * spec.sigma, spec.mu + 20 * spec.sigma, 8001)
    z = (lt - spec.mu) / spec.sigma
    h_w = spec.A * np.exp(-0.5 * z * z) / (spec.sigma * np.sqrt(2 * np.pi)) * (lt[1] - lt[0])
    w = t[:, None] / 10.0**lt
    d2E = ((w * w - w) * np.exp(-w)) @ h_w
    bias = LN10**2 / 12 * d2E / E / LN10
    glassy = t < 10.0**spec.mu
    y = 2 * np.pi / LN10
    ripple = 2 * abs(gamma(1j * y)) * np.max(spec.h_per_ln(t[glassy]) / E[glassy]) / LN10
    assert np.max(np.abs(d - bias)[glassy]) < 2 * ripple


def test_relaxation_modulus_obeys_time_temperature_superposition_and_broadcasts():
    s = _series()
    t = np.logspace(-3, 3, 7)
    T = np.array([[60.0], [120.0]])
    E_T = s.relaxation_modulus(t, T)
    assert E_T.shape == (2, 7)
    # at temperature T the reduced time is t / a(T) at the reference temperature
    np.testing.assert_allclose(E_T, s.relaxation_modulus(t / SHIFT.a(T)), rtol=1e-13)
    # limits: E(0) = E_glassy, E(inf) = E_eq
    assert s.relaxation_modulus(0.0) == pytest.approx(s.E_glassy)
    assert s.relaxation_modulus(1e12) == pytest.approx(s.E_eq)


# --- negative moduli ------------------------------------------------------------------------


def test_negative_moduli_are_merged_keeping_the_sum_or_refused():
    tau = st.relaxation_times(1e3, 1e-3, 7)
    E = np.array([2.0, 5.0, -0.5, 30.0, 40.0, 50.0, -1.0])
    E_neq = E.sum()
    tau_m, E_m, records = neg.resolve_negative_moduli(tau, E, E_neq, "merge", tolerance=0.05)
    assert np.all(E_m >= 0) and E_m.size == 5
    assert E_m.sum() == pytest.approx(E_neq, rel=1e-14)
    assert [r.i for r in records] == [3, 7]
    assert records[0].merged_into_tau == tau[3]  # the larger neighbour (30 > 5)
    assert records[1].merged_into_tau == tau[5]
    np.testing.assert_array_equal(tau_m, tau[[0, 1, 3, 4, 5]])
    with pytest.raises(InputError, match="exceeds 0.001 of E_neq"):
        neg.resolve_negative_moduli(tau, E, E_neq, "merge", tolerance=1e-3)
    with pytest.raises(InputError, match=r"i=3 \(tau=10 s, E=-0.5 MPa\)"):
        neg.resolve_negative_moduli(tau, E, E_neq, "raise")
    tau_k, E_k, rec_k = neg.resolve_negative_moduli(tau, E, E_neq, "keep")
    np.testing.assert_array_equal(E_k, E)
    assert [r.merged_into_tau for r in rec_k] == [None, None]


# --- rules and conversions ------------------------------------------------------------------


def _master_curve():
    spec = LogNormalH(A=660.0, mu=-9.0, sigma=3.5, E_eq=0.25)
    log10_t = np.linspace(-18.0, 5.0, 231)  # ends before the glassy plateau (z = -2.6)
    return spec, log10_t, np.log10(spec.E(10.0**log10_t))


def test_modulus_rules_and_poisson_conversions():
    spec, log10_t, log10_E = _master_curve()
    poly = sp.fit_log_polynomial(log10_t, log10_E, 7)
    assert st.equilibrium_modulus("min_measured", log10_E) == pytest.approx(10 ** log10_E[-1])
    assert st.equilibrium_modulus("polynomial_at_tmax", log10_E, poly) == pytest.approx(
        10 ** poly.value(5.0)
    )
    assert st.glassy_modulus("max_measured", log10_E) == pytest.approx(10 ** log10_E[0])
    assert st.glassy_modulus("polynomial_at_tmin", log10_E, poly) == pytest.approx(
        10 ** poly.value(-18.0)
    )
    with pytest.raises(ValueError, match="unknown E_eq rule"):
        st.equilibrium_modulus("median", log10_E)
    # the curve stops short of the glassy plateau, so the measured maximum is below what the
    # spectrum implies (E_N < 0 by 9 MPa with max_measured): use the polynomial rule
    fit = st.prony_from_master_curve(
        log10_t,
        log10_E,
        SHIFT,
        160.0,
        n_terms=24,
        E_glassy_rule="polynomial_at_tmin",
        nu_rubbery=0.5,
        nu_glassy=0.35,
    )
    s = fit.series
    # isotropic elasticity read backwards: E = 2 G (1 + nu), E = 3 kappa (1 - 2 nu)
    assert 2 * s.G_eq * (1 + 0.5) == pytest.approx(s.E_eq)
    np.testing.assert_allclose(2 * s.G * (1 + 0.35), s.E)
    assert 3 * s.kappa * (1 - 2 * 0.35) == pytest.approx(s.E_neq)
    assert s.E_eq + s.E.sum() == pytest.approx(s.E_glassy, rel=1e-12)
    assert s.E_eq == pytest.approx(10 ** log10_E.min()) and s.tau[0] == pytest.approx(5e4)
    assert s.E_glassy == pytest.approx(10 ** poly.value(-18.0))
    assert np.all(s.E >= 0)
    m = fit.metrics(log10_t, log10_E)
    assert m["n_terms"] == 24 and m["n_negative_moduli"] == 0
    # with the paper's max_measured rule the last term comes out negative (1.4 % of E_neq):
    # merged by default, keeping the sum; refused on request
    merged = st.prony_from_master_curve(log10_t, log10_E, SHIFT, 160.0, n_terms=24)
    assert [r.i for r in merged.negative_moduli] == [24]
    assert merged.series.E.size == 23 and np.all(merged.series.E > 0)
    assert merged.series.E.sum() == pytest.approx(merged.series.E_neq, rel=1e-12)
    assert merged.metrics(log10_t, log10_E)["negative_moduli_total"] < 0
    with pytest.raises(InputError, match="negative Prony moduli i=24"):
        st.prony_from_master_curve(log10_t, log10_E, SHIFT, 160.0, n_terms=24, on_negative="raise")
    assert m["prony_rms_log10E"] < 0.02  # known smooth spectrum, about 1 term per decade


def test_fit_error_is_zero_on_its_own_curve_and_measures_an_offset():
    s = _series()
    log10_t = np.linspace(-4, 4, 33)
    log10_E = np.log10(s.relaxation_modulus(10**log10_t))
    assert pr.fit_error(s, log10_t, log10_E)["rms_log10E"] < 1e-15
    err = pr.fit_error(s, log10_t, log10_E + 0.01)
    assert err["rms_log10E"] == pytest.approx(0.01) and err["max_log10E"] == pytest.approx(0.01)


# --- the card ---------------------------------------------------------------------------------


def test_json_round_trip_and_contract_keys(tmp_path):
    s = _series()
    path = tmp_path / "prony.json"
    s.save_json(path)
    d = json.loads(path.read_text())
    assert set(d) == set(pr.PRONY_KEYS)
    back = pr.PronySeries.load_json(path)
    for key in pr.PRONY_KEYS:
        if key == "shift":
            assert back.shift == s.shift
        else:
            np.testing.assert_array_equal(getattr(back, key), getattr(s, key))
    frame = s.to_frame()
    assert list(frame.columns) == ["i", "tau_s", "E_MPa", "G_MPa"]
    assert frame["i"].tolist() == [1, 2, 3]
    s.to_csv(tmp_path / "prony.csv")
    assert (tmp_path / "prony.csv").read_text().startswith("i,tau_s,E_MPa,G_MPa")


def test_bad_cards_name_the_key():
    d = _series().to_dict()
    del d["kappa"]
    with pytest.raises(InputError, match="prony.json:kappa: missing key"):
        pr.PronySeries.from_dict(d)
    d = _series().to_dict()
    d["tau"] = d["tau"][::-1]
    with pytest.raises(InputError, match="tau: relaxation times must be positive and descending"):
        pr.PronySeries.from_dict(d)
    d = _series().to_dict()
    d["G"] = d["G"][:2]
    with pytest.raises(InputError, match="G: must be 3 finite numbers"):
        pr.PronySeries.from_dict(d)
