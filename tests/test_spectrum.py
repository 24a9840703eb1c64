"""Tests of smpvisco.identification.spectrum against closed forms and independent quadrature."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import gamma, ndtr

from smpvisco.core.errors import InputError
from smpvisco.identification import spectrum as sp

LN10 = np.log(10.0)
C_MM, B_MM = sp.SS_METHODS["moment_matched"]


class LogNormal:
    """h per unit ln tau: A N(ln tau; mu, sigma), plus E_eq. Exact E and log-derivatives."""

    def __init__(self, A, mu_log10, sigma_decades, E_eq):
        self.A, self.E_eq = A, E_eq
        self.mu, self.sigma = mu_log10 * LN10, sigma_decades * LN10

    def h(self, u):  # u = ln tau
        z = (u - self.mu) / self.sigma
        return self.A * np.exp(-0.5 * z * z) / (self.sigma * np.sqrt(2 * np.pi))

    def H(self, tau, tau_top=np.inf):
        z = (np.log(tau) - self.mu) / self.sigma
        z_top = (np.log(tau_top) - self.mu) / self.sigma
        return self.E_eq + self.A * (ndtr(z_top) - ndtr(z))

    def _moments(self, x):
        """E, dE/dln t, d2E/d(ln t)^2 at ln t = x, by quad over ln tau (eq. 4)."""
        lo, hi = self.mu - 12 * self.sigma, self.mu + 12 * self.sigma

        def integral(f):
            return quad(lambda u: self.h(u) * f(np.exp(x - u)), lo, hi, points=[x], limit=400)[0]

        E = self.E_eq + integral(lambda w: np.exp(-w))
        dE = integral(lambda w: -w * np.exp(-w))
        d2E = integral(lambda w: (w * w - w) * np.exp(-w))
        return E, dE, d2E

    # the duck-typed interface of LogPolynomial (log10 units)
    def value(self, log10_t):
        return np.array([np.log10(self._moments(x * LN10)[0]) for x in np.ravel(log10_t)])

    def slope(self, log10_t):
        return np.array([m[1] / m[0] for m in (self._moments(x * LN10) for x in np.ravel(log10_t))])

    def curvature(self, log10_t):
        out = []
        for x in np.ravel(log10_t):
            E, dE, d2E = self._moments(x * LN10)
            out.append(LN10 * (d2E / E - (dE / E) ** 2))
        return np.array(out)


# --- the polynomial fit -------------------------------------------------------------------


def test_log_polynomial_reproduces_a_polynomial_and_its_derivatives_on_a_wide_span():
    coeffs = [2.0, -0.15, -3e-3, 1e-4, 2e-6]  # in log10 t, ascending
    log10_t = np.linspace(-21.0, 6.0, 300)
    y = np.polynomial.polynomial.polyval(log10_t, coeffs)
    fit = sp.fit_log_polynomial(log10_t, y, order=7)
    d1 = np.polynomial.polynomial.polyval(log10_t, np.polynomial.polynomial.polyder(coeffs))
    d2 = np.polynomial.polynomial.polyval(log10_t, np.polynomial.polynomial.polyder(coeffs, 2))
    # the data lie in the model space, so only rounding remains; the scaled abscissa keeps
    # the conditioning near 1 (unscaled, 21^7 ~ 2e9 would cost ~9 digits)
    assert np.max(np.abs(fit.value(log10_t) - y)) < 1e-10
    assert np.max(np.abs(fit.slope(log10_t) - d1)) < 1e-10
    assert np.max(np.abs(fit.curvature(log10_t) - d2)) < 1e-10
    assert fit.rms_residual < 1e-10
    assert (fit.log10_t_min, fit.log10_t_max, fit.order) == (-21.0, 6.0, 7)
    again = sp.LogPolynomial.from_dict(fit.to_dict())
    assert again == fit


def test_bad_master_curve_is_an_input_error_naming_the_problem():
    with pytest.raises(InputError, match="log10_t has 3 values, log10_E 2"):
        sp.fit_log_polynomial([1, 2, 3], [1, 2])
    with pytest.raises(InputError, match="row 1"):
        sp.fit_log_polynomial(np.arange(20.0), np.r_[1.0, np.nan, np.ones(18)])
    with pytest.raises(InputError, match="at least 9 needed"):
        sp.fit_log_polynomial(np.arange(5.0), np.ones(5), order=7)
    with pytest.raises(InputError, match="missing key"):
        sp.LogPolynomial.from_dict({"log10_t_min": 0.0})


# --- eq. 5 ----------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [0.05, 0.2, 0.5])
def test_exact_spectrum_of_a_power_law(n):
    # E = A t^-n has h = A tau^-n / Gamma(n) per ln tau; check by integrating eq. 4 back
    A, t = 3.0, 7.0

    def integrand(u):
        return A * np.exp(-n * u) / gamma(n) * np.exp(-t * np.exp(min(-u, 700.0)))

    # split at ln t; the tail to long tau decays only like exp(-n u), so keep it infinite
    val = quad(integrand, -np.inf, np.log(t), limit=400)[0]
    val += quad(integrand, np.log(t), np.inf, limit=400)[0]
    assert val == pytest.approx(A * t**-n, rel=1e-8)  # quad accuracy


@pytest.mark.parametrize("n", [0.05, 0.2, 0.5])
def test_eq5_on_a_power_law_has_exactly_the_derived_error(n):
    A = 50.0
    log10_t = np.linspace(-5.0, 5.0, 50)
    fit = sp.fit_log_polynomial(log10_t, np.log10(A) - n * log10_t, order=7)
    tau = np.logspace(-4, 4, 9)
    exact = A * tau**-n / gamma(n)
    # paper form: t^2 E''(t) at t = 2 tau = A n (n+1) (2 tau)^-n, so the ratio to the exact
    # spectrum is Gamma(2+n)/2^n (about 1 - 0.27 n for small n): the first-order bias of
    # the Gamma(2) smoothing kernel. Only rounding separates the two (1e-9).
    ratio = sp.schwarzl_staverman(fit, tau) / exact
    np.testing.assert_allclose(ratio, gamma(2 + n) / 2**n, rtol=1e-9)
    # moment-matched variant: Gamma(1+n) (1 + c n) / b^n, = 1 + O(n^3)
    ratio_mm = sp.schwarzl_staverman(fit, tau, "moment_matched") / exact
    np.testing.assert_allclose(ratio_mm, gamma(1 + n) * (1 + C_MM * n) / B_MM**n, rtol=1e-9)
    assert abs(ratio_mm[0] - 1.0) < 0.3 * n**3  # third order: 2e-3 at n=0.2, 0.022 at n=0.5
    assert abs(ratio[0] - 1.0) > 0.1 * n  # the paper form is first-order: 1 - 0.27 n + O(n^2)


@pytest.mark.parametrize("method", ["paper", "moment_matched"])
def test_eq5_with_exact_derivatives_is_the_kernel_smoothed_true_spectrum(method):
    # The docstring's derivation: h_SS(u) = integral h(u + ln b - z) k(z) dz with
    # k = -K' + c K'' (K(y) = exp(-e^y)) = e^z exp(-e^z) (1 - c + c e^z). Computed here by
    # independent quadrature from the true h; eq. 5 sees only E and its derivatives.
    spec = LogNormal(A=400.0, mu_log10=-3.0, sigma_decades=1.2, E_eq=0.5)
    c, b = sp.SS_METHODS[method]
    tau = np.logspace(-7.0, 1.0, 9)
    h_ss = sp.schwarzl_staverman(spec, tau, method)

    def smoothed(u):
        def kernel(z):
            w = np.exp(z)
            return w * np.exp(-w) * (1 - c + c * w)

        return quad(lambda z: spec.h(u + np.log(b) - z) * kernel(z), -50, 6, limit=400)[0]

    expected = np.array([smoothed(u) for u in np.log(tau)])
    # both sides are quadratures good to ~1e-9 relative; the log-derivative route loses a
    # few digits where E'' is a small difference, hence 1e-6 of the peak
    np.testing.assert_allclose(h_ss, expected, atol=1e-6 * spec.h(spec.mu))


def test_eq5_on_a_polynomial_fit_recovers_a_broad_lognormal_within_its_bias():
    # A broad spectrum over the window: a 7th-order fit is then nearly exact, and the error
    # left is eq. 5's own bias h_SS - h = 0.270 h' + 0.359 h'' + ... (expansion of the
    # Gamma(2) kernel: mean psi(2) - ln 2 offset, second moment (psi'(2) + 0.270^2)/2).
    spec = LogNormal(A=600.0, mu_log10=-5.0, sigma_decades=3.0, E_eq=1.0)
    log10_t = np.linspace(-12.0, 2.0, 57)
    fit = sp.fit_log_polynomial(log10_t, spec.value(log10_t), order=7)
    assert fit.rms_residual < 2e-3
    tau = np.logspace(-11.0, 1.0, 25) / 2.0  # one decade inside each end of the span
    u = np.log(tau)
    s = spec.sigma
    h = spec.h(u)
    dh = -h * (u - spec.mu) / s**2
    d2h = h * (((u - spec.mu) / s) ** 2 - 1) / s**2
    first_order = np.abs(0.270 * dh + 0.359 * d2h)
    h_ss = sp.schwarzl_staverman(fit, tau)
    # allowance: twice the leading bias term (the series is asymptotic, next terms are of
    # the same sign pattern) plus 1 % of the peak for the polynomial's derivative error
    tol = 2.0 * first_order + 0.01 * spec.h(spec.mu)
    assert np.all(np.abs(h_ss - h) <= tol)
    # and the bias is real: eq. 5 is visibly shifted towards short tau on the flanks
    assert np.max(np.abs(h_ss - h)) > 0.01 * spec.h(spec.mu)


# --- eq. 6 ----------------------------------------------------------------------------------


def test_cumulative_spectrum_matches_the_closed_form_and_tends_to_E_eq():
    spec = LogNormal(A=300.0, mu_log10=-2.0, sigma_decades=1.5, E_eq=0.7)
    tau = sp.spectrum_grid(-10.0, 6.0, points_per_decade=50)
    H = sp.cumulative_spectrum(tau, spec.h(np.log(tau)), spec.E_eq)
    # trapezoid error (Euler-Maclaurin) = (d^2/12) [h'(a) - h'(b)] + O(d^4) <= (d^2/6) max|h'|
    # with d = ln10/50 and max|h'| = A / (sigma^2 sqrt(2 pi e)): 7e-6 A
    np.testing.assert_allclose(H, spec.H(tau, tau_top=tau[-1]), atol=1e-5 * spec.A)
    assert H[-1] == spec.E_eq
    assert np.all(np.diff(H) <= 0)  # non-negative h: H falls with tau
    with pytest.raises(ValueError, match="ascending"):
        sp.cumulative_spectrum(tau[::-1], spec.h(np.log(tau)), 1.0)


def test_span_rule_of_the_spectrum_grid():
    tau = sp.spectrum_grid(-21.0, 6.0, points_per_decade=50)
    assert tau[0] == pytest.approx(1e-21 / 2) and tau[-1] == pytest.approx(1e6 / 2)
    assert np.allclose(np.diff(np.log10(tau)), 27.0 / (tau.size - 1))


def test_negative_h_is_reported_and_integrated_signed_not_clipped():
    # log10 E = 2 - 0.1 x - 0.03 x^2 (x = log10 t - 5): the concave fit gives h < 0 where
    # s - s^2 - s2/ln10 > 0, i.e. at short times (s -> +0.2 at x = -5). Closed form here.
    log10_t = np.linspace(0.0, 10.0, 101)
    x = log10_t - 5.0
    fit = sp.fit_log_polynomial(log10_t, 2.0 - 0.1 * x - 0.03 * x * x, order=2)
    result = sp.schwarzl_staverman_spectrum(fit, E_eq=1.0, points_per_decade=50)
    xt = np.log10(2.0 * result.tau) - 5.0
    s, s2 = -0.1 - 0.06 * xt, -0.06
    h_closed = -(10 ** (2.0 - 0.1 * xt - 0.03 * xt * xt)) * (s - s * s - s2 / LN10)
    np.testing.assert_allclose(result.h, h_closed, rtol=1e-10)
    neg = h_closed < 0
    assert neg.any()
    report = result.negative
    assert report.count == neg.sum()
    assert report.tau_min == result.tau[neg].min() and report.tau_max == result.tau[neg].max()
    assert report.h_min == pytest.approx(h_closed.min())
    assert report.integral < 0
    # H integrates the signed h: it rises with tau where h < 0 (a clipped h could not)
    assert np.any(np.diff(result.H)[neg[:-1] & neg[1:]] > 0)


# --- route 2 and the comparison -----------------------------------------------------------


def _two_process_curve(noise=0.0, seed=0):
    a = LogNormal(A=450.0, mu_log10=-8.0, sigma_decades=2.0, E_eq=0.0)
    b = LogNormal(A=50.0, mu_log10=-1.0, sigma_decades=1.5, E_eq=0.0)
    E_eq = 0.5
    log10_t = np.linspace(-14.0, 4.0, 361)
    tau_q = np.logspace(-26, 14, 4001)  # dense quadrature grid for the exact E(t)
    w = np.gradient(np.log(tau_q))
    h_q = a.h(np.log(tau_q)) + b.h(np.log(tau_q))
    E = E_eq + np.exp(-(10.0**log10_t)[:, None] / tau_q) @ (h_q * w)
    rng = np.random.default_rng(seed)
    E = E * (1.0 + noise * rng.standard_normal(E.size))

    def H(tau):
        return E_eq + a.H(tau, tau_top=5e3) - a.E_eq + b.H(tau, tau_top=5e3) - b.E_eq

    return log10_t, np.log10(E), E_eq, H


def test_nnls_recovers_a_known_spectrum_and_agrees_with_schwarzl_staverman():
    log10_t, log10_E, E_eq, H_true = _two_process_curve()
    nnls, choice = sp.nnls_spectrum(log10_t, log10_E, E_eq, points_per_decade=10)
    assert choice.rule == "gcv" and choice.lam_grid[0] <= choice.lam <= choice.lam_grid[-1]
    assert np.all(nnls.h >= 0) and nnls.negative.count == 0
    err = sp.rms_log10_error(nnls, log10_t, log10_E)
    # noise-free data that the model can represent: only the regularisation costs accuracy
    assert err["rms"] < 2e-3
    # away from the long-time end of the data: there modes with tau ~ t_max decay only
    # partly inside the window and trade off against E_eq, so h is weakly determined
    # (the last 3 decades); there a small absolute error is a large one in log10 H ~ E_eq
    d_true = np.abs(np.log10(nnls.H) - np.log10(H_true(nnls.tau)))
    assert d_true[(nnls.tau > 1e-13) & (nnls.tau < 1e1)].max() < 0.01
    assert d_true[(nnls.tau > 1e-13) & (nnls.tau < 1e2)].max() < 0.03

    fit = sp.fit_log_polynomial(log10_t, log10_E, order=7)
    ss = sp.schwarzl_staverman_spectrum(fit, E_eq)
    cmp = sp.compare_routes(ss, nnls, log10_t, log10_E, interior_margin_decades=2.0)
    # eq. 5 samples h about 0.27 ln units (0.117 decade) too far to long tau, so
    # log10 H_SS(tau) ~ log10 H(tau 10^0.117): allow that shift times the steepest slope of
    # log10 H over the interior, plus the NNLS accuracy above and 0.01 for the fit
    lt = np.log10(ss.tau)
    interior = (lt >= cmp["interior_log10_tau"][0]) & (lt <= cmp["interior_log10_tau"][1])
    slope = np.abs(np.gradient(np.log10(H_true(ss.tau)), lt))[interior].max()
    assert cmp["max_abs_delta_log10_H"] < 0.117 * slope + 0.01 + 0.01
    assert cmp["rms_log10_E_nnls"] == pytest.approx(err["rms"])
    assert cmp["rms_log10_E_ss_paper"] < 0.03


def test_nnls_with_noise_fits_to_the_noise_level():
    noise = 0.002  # 0.2 % multiplicative, as the virtual instrument
    log10_t, log10_E, E_eq, _ = _two_process_curve(noise=noise, seed=3)
    sigma_log10 = noise / LN10
    nnls, choice = sp.nnls_spectrum(log10_t, log10_E, E_eq, points_per_decade=10)
    err = sp.rms_log10_error(nnls, log10_t, log10_E)
    # a good lambda neither overfits (RMS well below the noise: 181 unknowns for 361
    # points could halve it) nor oversmooths (well above it); bins hold ~1 point here
    assert 0.8 * sigma_log10 < err["rms"] < 1.25 * sigma_log10, (err, choice.lam)
    noiseless, choice0 = sp.nnls_spectrum(*_two_process_curve()[:3], points_per_decade=10)
    assert choice.lam > choice0.lam  # GCV smooths more when the data are noisy
    with pytest.raises(ValueError, match="unknown regularisation rule"):
        sp.nnls_spectrum(log10_t, log10_E, E_eq, rule="magic")


def test_log10_cumulative_on_interpolates_inside_the_grid_only():
    # constant h over ln tau: the trapezoid is exact, H = E_eq + c (ln tau_top - ln tau)
    tau = np.logspace(-2.0, 2.0, 41)
    c, E_eq = 3.0, 2.0
    spectrum = sp.Spectrum(
        tau,
        np.full(tau.size, c),
        sp.cumulative_spectrum(tau, np.full(tau.size, c), E_eq),
        E_eq,
        "test",
        sp.negative_report(tau, np.full(tau.size, c)),
    )
    x = np.array([-3.0, -1.5, 0.25, 2.0, 2.5])
    got = sp.log10_cumulative_on(spectrum, x)
    inside = np.log10(E_eq + c * np.log(10.0) * (2.0 - x[1:4]))
    assert np.isnan(got[0]) and np.isnan(got[-1])  # beyond the span: not determined
    # log-linear interpolation of a function linear in ln tau is exact
    assert got[1:4] == pytest.approx(inside, rel=1e-12)
