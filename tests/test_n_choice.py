"""N chosen on measured points at their noise; the Tikhonov card and its roughness."""

from __future__ import annotations

import numpy as np
import pytest

from smpvisco.identification.kramers_kronig import prony_design
from smpvisco.identification.n_choice import choose_n_on_measurements, roughness
from smpvisco.identification.tikhonov import tikhonov_spectrum

TAU = 10.0 ** np.arange(5.0, -5.25, -0.25)
E_I = 50.0 * np.exp(-0.5 * (np.log10(TAU) / 2.0) ** 2)
E_EQ = 4.0
SIGMA = 0.01


def noisy(seed=1):
    lw = np.linspace(-3.0, 3.0, 121)
    S, L = prony_design(10.0**lw, TAU)
    x = np.concatenate([[E_EQ], E_I])
    rng = np.random.default_rng(seed)
    ys = np.log10(S @ x) + rng.normal(0, SIGMA, lw.size)
    yl = np.log10(L @ x) + rng.normal(0, SIGMA, lw.size)
    return lw, ys, yl


def test_roughness_of_geometric_and_alternating_moduli():
    assert roughness(2.0 ** -np.arange(8.0)) == pytest.approx(0.0, abs=1e-12)
    alternating = np.tile([1.0, 2.5], 5)
    assert roughness(alternating) == pytest.approx(2 * np.log10(2.5), rel=1e-12)


def test_discrepancy_stops_at_the_noise():
    lw, ys, yl = noisy()
    choice = choose_n_on_measurements(lw, ys, yl, SIGMA, range(3, 30))
    assert choice.reached_noise
    rms = dict(choice.rms_curve)
    assert rms[choice.n_terms] <= 1.1 * SIGMA
    assert rms[choice.n_terms - 1] > 1.1 * SIGMA  # the smallest such N
    # a smooth spectrum over 6 decades needs a handful of terms, not the 2/decade maximum
    assert choice.n_terms < 20


def test_plateau_when_the_noise_cannot_be_reached():
    lw, ys, yl = noisy()
    # E'' 2x too large: no causal series fits both; the RMS levels off far above sigma
    choice = choose_n_on_measurements(lw, ys, yl + np.log10(2.0), SIGMA, range(3, 30))
    assert not choice.reached_noise
    rms = np.array([r for _, r in choice.rms_curve])
    assert dict(choice.rms_curve)[choice.n_terms] <= 1.05 * rms.min() + 1e-15


def test_tikhonov_card_is_smooth_and_fits_to_the_noise():
    lw, ys, yl = noisy()
    smooth = tikhonov_spectrum(lw, ys, yl, per_decade=5.0, rule="gcv")
    rough = tikhonov_spectrum(lw, ys, yl, per_decade=5.0, rule="gcv", lambdas=[0.0])
    # GCV keeps the fit at the noise (RMS of pure noise 0.01; a smooth fit slightly above)
    assert smooth.rms_log10 < 1.3 * SIGMA
    assert smooth.roughness_log10 < 0.5 * rough.roughness_log10
    lambdas = [s[0] for s in smooth.scan]
    assert lambdas[0] < smooth.lam < lambdas[-1]  # an interior minimum of GCV


def test_lcurve_rule_gives_a_smooth_card_too():
    lw, ys, yl = noisy()
    smooth = tikhonov_spectrum(lw, ys, yl, per_decade=5.0, rule="lcurve")
    assert smooth.rms_log10 < 2 * SIGMA
    assert np.isfinite(smooth.roughness_log10)


def test_relaxation_route_stops_at_the_noise_too():
    from smpvisco.identification.n_choice import AutoTerms, choose_n_terms
    from smpvisco.identification.superposition import scatter_noise

    lt = np.linspace(-3.0, 3.0, 200)
    E = E_EQ + np.exp(-(10.0 ** lt[:, None]) / TAU[None, :]) @ E_I
    rng = np.random.default_rng(5)
    lE = np.log10(E) + rng.normal(0, SIGMA, lt.size)
    noise = scatter_noise(lt, lE)
    # dof-corrected: an unbiased estimate of sigma^2; with 200 - 29 dof its relative
    # standard error is 1/sqrt(2 * 171) = 5 %, so +-15 % is 3 standard errors
    assert 0.85 * SIGMA < noise < 1.15 * SIGMA
    n, curve = choose_n_terms(lt, lE, AutoTerms(criterion="discrepancy"), margin_decades=1.0)
    rms = dict(curve)
    assert rms[n] <= 1.1 * noise < rms[n - 1]  # the smallest N at the noise
    assert n < max(rms)
