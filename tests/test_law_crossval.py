"""Model-form error of the shift law (smpvisco.identification.shift.law_crossval) against
cases with known answers: an exact law, a kinked truth no smooth law follows, Akaike
weights and the Birge factor by hand."""

import math

import numpy as np
import pandas as pd
import pytest

from smpvisco.identification.shift.candidates import fit_shift_laws
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.shift.function_tg import PiecewiseLaw
from smpvisco.identification.shift.law_crossval import (
    akaike_weights,
    birge_factor,
    choice_spread,
    fit_law,
    loo_errors,
    loo_noise_variance,
    model_form_record,
    model_form_sigma,
)
from smpvisco.identification.shift.laws import shift_fit_content

T = np.linspace(-20.0, 80.0, 15)
T_REF = 30.0
ARRHENIUS = ShiftFunction.arrhenius(200e3, T_REF)
# Arrhenius below T_g = 30 degC, WLF above: the slope jumps at T_g (a thermoset's kink)
KINKED = PiecewiseLaw(30.0, 400e3, 10.0, 60.0, T_ref=T_REF)


def test_birge_factor_inflates_only_beyond_the_noise_model():
    assert birge_factor(0.5) == 1.0
    assert birge_factor(4.0) == 2.0
    assert birge_factor(float("nan")) == 1.0
    assert birge_factor(None) == 1.0


def test_exact_law_predicts_the_left_out_factor_exactly():
    y = ARRHENIUS.log10a(T)
    errors = loo_errors("arrhenius", T, y, np.ones(T.size), T_ref=T_REF)
    assert np.isnan(errors[np.argmin(np.abs(T - T_REF))])  # the reference is not predicted
    # noise-free and the law exact: a closed-form fit, so only rounding is left
    assert np.nanmax(np.abs(errors)) < 1e-10


def test_exact_law_has_leave_one_out_errors_at_the_noise():
    sigma = 0.05
    ratios, model_forms = [], []
    for seed in range(20):
        y = ARRHENIUS.log10a(T) + np.random.default_rng(seed).normal(0.0, sigma, T.size)
        errors = loo_errors("arrhenius", T, y, np.full(T.size, 1 / sigma), T_ref=T_REF)
        loo, noise, model_form = model_form_sigma(errors, np.full(T.size, sigma))
        ratios.append(loo / noise)
        model_forms.append(model_form)
    # E e_i^2 = sigma^2 (1 + h_i), h_i ~ 1/14 for a one-parameter law on 14 free factors:
    # the mean ratio is ~1.03, its standard error over 20 x 14 errors ~0.04
    assert 0.9 < np.mean(ratios) < 1.15
    # the model-form part is what is left beyond the noise: small for the exact law
    assert np.median(model_forms) < 0.5 * sigma


def test_model_form_sigma_with_one_noise_is_the_difference_of_the_squares():
    """With one std for every factor the excess-dispersion root has a closed form."""
    rng = np.random.default_rng(3)
    for sigma in (0.01, 0.1):
        for scale in (0.5, 1.5, 4.0):
            errors = rng.normal(0.0, scale * sigma, 12)
            _, _, model_form = model_form_sigma(errors, np.full(12, sigma))
            expected = math.sqrt(max(0.0, np.mean(errors**2) - sigma**2))
            # brentq's rtol 1e-12 on s^2
            assert model_form == pytest.approx(expected, rel=1e-9, abs=1e-15)
    # no noise at all: every error is model form, s = RMS (at the bracket's end, where
    # rounding decides the sign of the root function: a given master curve's factors)
    for seed in range(50):
        errors = np.random.default_rng(seed).normal(0.0, 0.3, 9)
        loo, _, model_form = model_form_sigma(errors, np.zeros(9))
        assert model_form == pytest.approx(loo, rel=1e-9)


def test_model_form_sigma_is_not_the_noise_of_a_barely_determined_factor():
    """Factors whose std spans three decades (as on a rubbery plateau): the law's own error
    s0 is recovered, and pure noise gives no model form. The difference of the unweighted
    mean squares would take the noisiest factor's scatter for model form (at s0 it is 0 in
    most draws and 0.2-0.45 in a quarter of them)."""
    std = np.logspace(-3.0, 0.0, 15)
    s0 = 0.05
    draws = [np.random.default_rng(seed).normal(size=std.size) for seed in range(400)]
    with_law_error = [model_form_sigma(z * np.hypot(std, s0), std)[2] for z in draws]
    noise_only = [model_form_sigma(z * std, std)[2] for z in draws]
    # the estimate's spread over draws is about 0.016 (its 5-95 % range 0.025-0.089), so the
    # median of 400 is known to about 0.001: +-20 % is some ten of its standard errors
    assert np.median(with_law_error) == pytest.approx(s0, rel=0.2)
    assert np.percentile(with_law_error, 95) < 2.0 * s0
    # no law error: 0 in about half the draws, and small beside s0 in nearly all
    assert np.median(noise_only) < 1e-3
    assert np.percentile(noise_only, 90) < 0.5 * s0


def _chain(rng, step_sd):
    """Factors as a chain gives them: sums of independent neighbour shifts from the
    reference (T_REF's neighbour), with their covariance L diag(sd^2) L^T."""
    ref = int(np.argmin(np.abs(T - T_REF)))
    L = np.zeros((T.size, T.size - 1))
    for k in range(T.size):
        if k < ref:
            L[k, k:ref] = 1.0
        elif k > ref:
            L[k, ref:k] = -1.0
    cov = (L * step_sd**2) @ L.T
    walk = L @ rng.normal(0.0, step_sd, T.size - 1) if rng is not None else None
    return walk, cov, ref


@pytest.mark.parametrize("law", ["polynomial", "arrhenius", "wlf"])
def test_loo_noise_variance_is_the_errors_linear_map_on_the_covariance(law):
    """diag(M C M^T) from the hat matrix against M taken by refitting without each factor
    (loo_errors moved one factor at a time): the same map, so the same variances."""
    rng = np.random.default_rng(5)
    walk, cov, _ = _chain(rng, np.full(T.size - 1, 0.02))
    y = ARRHENIUS.log10a(T) + walk
    w = 1.0 / np.sqrt(np.diag(cov) + 1e-4)
    v = loo_noise_variance(law, T, y, w, cov, T_ref=T_REF)
    base = loo_errors(law, T, y, w, T_ref=T_REF)
    M = np.zeros((T.size, T.size))
    for j in range(T.size):
        moved = y.copy()
        moved[j] += 1e-5
        M[:, j] = (loo_errors(law, T, moved, w, T_ref=T_REF) - base) / 1e-5
    use = np.isfinite(base)
    direct = np.einsum("ij,jk,ik->i", M[use][:, use], cov[use][:, use], M[use][:, use])
    # polynomial and Arrhenius are linear in their parameters: the leave-one-out identity
    # e_i = r_i / (1 - h_ii) is exact, only the differences' rounding (~1e-10 relative)
    # is left; WLF is fitted iteratively, first order in the 1e-4 and 1e-5 decade steps
    rel = 1e-6 if law != "wlf" else 2e-2
    np.testing.assert_allclose(v[use], direct, rtol=rel)


def test_loo_errors_of_an_exact_law_on_chained_factors_have_unit_variance():
    """Chained factors around an exact Arrhenius law: over 1,000 chains each error's mean
    square is its loo_noise_variance, and no model form is found; the factors' std would
    overstate that noise (neighbours share it)."""
    step_sd = np.linspace(0.03, 0.005, T.size - 1)
    _, cov, _ = _chain(None, step_sd)
    w = 1.0 / np.sqrt(np.diag(cov) + 1e-6)
    std = np.sqrt(np.diag(cov))
    # Arrhenius is linear in its parameter: M, so v, does not depend on the factors
    v = loo_noise_variance("arrhenius", T, ARRHENIUS.log10a(T), w, cov, T_ref=T_REF)
    free = np.abs(T - T_REF) > 0.5
    assert np.all(np.isfinite(v[free])) and np.mean(v[free] / std[free] ** 2) < 0.8
    chains = [_chain(np.random.default_rng(seed), step_sd)[0] for seed in range(1000)]
    errors = np.array(
        [loo_errors("arrhenius", T, ARRHENIUS.log10a(T) + c, w, T_ref=T_REF) for c in chains]
    )
    # the pooled ratio over three blocks of 1,000 chains measured 0.95-1.04: +-0.15 is
    # three of their standard deviations
    ratio = np.mean(np.mean(errors[:, free] ** 2, axis=0) / v[free])
    assert ratio == pytest.approx(1.0, abs=0.15)
    sigmas = [model_form_sigma(e, std, v) for e in errors[:200]]
    noise = np.mean([n for _, n, _ in sigmas])
    sigmas = [s for _, _, s in sigmas]
    # no law error: s is 0 in most chains; an excess dispersion of 14 correlated errors has
    # a sampling spread of the order of their noise, so it may reach that noise in the
    # upper tail but not beyond it (measured: 75th percentile 0.004-0.010, 90th
    # 0.020-0.027, against a noise RMS of 0.033)
    assert np.median(sigmas) < 1e-3
    assert np.percentile(sigmas, 90) < noise
    # the same chains off the law by 0.05 decades per factor (the reference stays 0): it
    # is recovered (measured median 0.049-0.0496, 5-95 % 0.025-0.078; the median of 200 is
    # known to about 0.003)
    rng = np.random.default_rng(99)
    recovered = []
    for c in chains[:200]:
        off = np.where(free, rng.normal(0.0, 0.05, T.size), 0.0)
        e = loo_errors("arrhenius", T, ARRHENIUS.log10a(T) + c + off, w, T_ref=T_REF)
        recovered.append(model_form_sigma(e, std, v)[2])
    assert np.median(recovered) == pytest.approx(0.05, rel=0.2)


def test_kinked_truth_gives_a_smooth_law_its_misfit():
    y = KINKED.log10a(T)
    weights = np.ones(T.size)
    misfit = fit_law("arrhenius", T, y, weights, T_ref=T_REF).rms_log10a
    errors = loo_errors("arrhenius", T, y, weights, T_ref=T_REF)
    loo, _, model_form = model_form_sigma(errors, np.zeros(T.size))
    assert misfit > 0.3  # the kink is far beyond any noise here
    # a left-out factor lies off the law by its residual, enlarged by its leverage
    # (1 / (1 - h_i) > 1); with 14 factors and one parameter the leverages stay small
    assert misfit <= loo <= 1.5 * misfit
    assert model_form == pytest.approx(loo)  # no noise: all of it is model form
    # the law that can follow the kink (T_g given) predicts every factor
    exact = loo_errors("piecewise", T, y, weights, T_ref=T_REF, T_g=30.0)
    assert np.nanmax(np.abs(exact)) < 1e-6


def test_akaike_weights_by_hand():
    weights = akaike_weights({"a": 10.0, "b": 12.0, "c": 30.0, "d": math.inf, "e": None})
    assert set(weights) == {"a", "b"}  # c is 20 beyond, d and e have no AICc
    assert weights["a"] == pytest.approx(1 / (1 + math.exp(-1)))
    assert weights["b"] == pytest.approx(math.exp(-1) / (1 + math.exp(-1)))


def test_choice_spread_by_hand():
    other = ShiftFunction.arrhenius(250e3, T_REF)
    functions = {"arrhenius": ARRHENIUS, "other": other}
    spread = choice_spread(functions, {"arrhenius": 0.75, "other": 0.25}, "arrhenius", T)
    expected = 0.5 * np.abs(other.log10a(T) - ARRHENIUS.log10a(T))  # sqrt(0.25) |df|
    np.testing.assert_allclose(spread, expected, rtol=1e-12, atol=1e-15)


def test_model_form_record_on_kinked_factors_says_the_law_dominates():
    y = KINKED.log10a(T) + np.random.default_rng(1).normal(0.0, 0.01, T.size)
    std = np.full(T.size, 0.01)
    std[np.argmin(np.abs(T - T_REF))] = 0.0
    factors = pd.DataFrame({"temperature_C": T, "log10_aT": y, "log10_aT_std": std})
    laws, _ = fit_shift_laws(T, y, 1 / np.sqrt(std**2 + 1e-6), T_ref=T_REF)
    content = shift_fit_content(laws, "arrhenius", T_REF, "arrhenius")
    record = model_form_record(factors, content, 9.0, laws=("arrhenius",))
    assert record["birge_factor"] == 3.0
    assert record["selected_model_form_sigma"] > 10 * 0.01
    assert record["model_form_dominates"]
    assert set(record["laws"]) == {"arrhenius"}


def test_virtual_kinked_specimen_gives_smooth_laws_their_misfit(tmp_path):
    """The generated virtual specimen with a kink at T_g (data/reference/virtual_kinked.yaml):
    no smooth law follows its factors, and their leave-one-out errors say so."""
    from smpvisco.identification.dataset import load_dataset
    from smpvisco.identification.shift.time_domain import shift_segments
    from smpvisco.synthetic import truth_file, virtual

    path = "data/reference/virtual_kinked.yaml"
    virtual.generate(path, tmp_path, seed=1)
    segments, _ = load_dataset(tmp_path / "relaxation", "segments", {})
    shifted = shift_segments(segments, T_ref=85.0, selected_fit="arrhenius")
    truth = truth_file.load_truth(path).shift
    factors = shifted.factors
    T = factors["temperature_C"].to_numpy()
    # Arrhenius's distance from the truth over the interior factors (the hottest one sits
    # on the rubbery plateau, where a shift is barely determined)
    interior = T < 125.0
    error = shifted.arrhenius.function.log10a(T[interior]) - truth.log10a(T[interior])
    misfit = float(np.sqrt(np.mean(error**2)))
    record = model_form_record(factors, shifted.shift_fit_dict(), 1.0, laws=("arrhenius",))
    sigma = record["selected_model_form_sigma"]
    assert record["model_form_dominates"]
    # the law's error about the truth is what the leave-one-out measures, within a factor 2
    # (leverage, the hottest factor, and the truth's own curvature between the factors)
    assert 0.5 * misfit < sigma < 2.0 * misfit, (sigma, misfit)
    # far above the noise of the factors it is judged on: the hottest factor's own std is
    # decades (its pair's overlap is flat on the plateau, smpvisco.identification.shift.
    # pair_profile), so the noise is taken over the interior factors, as the misfit is
    noise = float(np.sqrt(np.mean(factors["log10_aT_std"].to_numpy()[interior] ** 2)))
    assert sigma > 20 * noise, (sigma, noise)
    assert shifted.metrics()["flat_overlap_pairs"] == [
        f"{factors['segment'].iloc[-2]}/{factors['segment'].iloc[-1]}"
    ]
