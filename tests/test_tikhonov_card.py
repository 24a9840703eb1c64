"""The smooth (Tikhonov) card of the master curve, and by config (prony_least_squares.smooth)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from smpvisco.identification import card_choice
from smpvisco.identification.kramers_kronig import log_nnls, prony_design
from smpvisco.identification.least_squares_grid import prony_grid
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.tikhonov import regularised_log_fit, tikhonov_relaxation

ROOT = Path(__file__).resolve().parents[1]
TAU = 10.0 ** np.arange(4.0, -4.25, -0.25)
E_I = 40.0 * np.exp(-0.5 * (np.log10(TAU) / 1.5) ** 2)  # a smooth (Gaussian) spectrum
E_EQ = 3.0
SIGMA = 0.003


def master_curve(seed=3):
    lt = np.linspace(-3.0, 3.0, 241)
    exact = E_EQ + np.exp(-(10.0 ** lt[:, None]) / TAU[None, :]) @ E_I
    return lt, np.log10(exact) + np.random.default_rng(seed).normal(0.0, SIGMA, lt.size)


def test_without_penalty_the_fit_is_the_unregularised_log_nnls():
    # an independent route: lambda = 0 leaves the log-space NNLS of kramers_kronig.log_nnls
    lt, lE = master_curve()
    tau = prony_grid(lt, 25)
    A = np.column_stack([np.ones(lt.size), np.exp(-(10.0 ** lt[:, None]) / tau[None, :])])
    _, _, _, rms = regularised_log_fit(A, lE, smooth_from=1, lambdas=[0.0])
    _, fitted = log_nnls(A, lE)
    # both are local Gauss-Newton minima of one convex-in-x problem: equal to 1 % of the RMS
    assert rms == pytest.approx(np.sqrt(np.mean((fitted - lE) ** 2)), rel=0.01)


def test_gcv_card_fits_to_the_noise_and_is_smooth():
    lt, lE = master_curve()
    smooth = tikhonov_relaxation(lt, lE, per_decade=5.0, rule="gcv")
    rough = tikhonov_relaxation(lt, lE, per_decade=5.0, rule="gcv", lambdas=[0.0])
    # RMS of the noise alone is SIGMA; a smooth fit stays within 30 % above it
    assert smooth.rms_log10 < 1.3 * SIGMA
    assert smooth.roughness_log10 < 0.5 * rough.roughness_log10
    lambdas = [s[0] for s in smooth.scan]
    assert lambdas[0] < smooth.lam < lambdas[-1]  # an interior minimum of GCV
    assert np.all(smooth.E >= 0) and np.all(np.diff(smooth.tau) < 0)
    # E_eq fitted: not identifiable here (the curve still relaxes at t_max = 1e3 s), but a
    # long-time limit: positive and below the smallest modulus (noise 3 sigma allowed)
    assert 0 < smooth.E_eq < 10 ** (lE.min() + 3 * SIGMA)


def test_a_held_equilibrium_modulus_is_kept():
    lt, lE = master_curve()
    smooth = tikhonov_relaxation(lt, lE, rule="lcurve", E_eq=2.5)
    assert smooth.E_eq == 2.5
    assert np.all(smooth.E >= 0) and np.isfinite(smooth.roughness_log10)


@pytest.mark.parametrize("rule", ["gcv", "lcurve"])
def test_smooth_card_by_config_is_a_prony_card(rule):
    lt, lE = master_curve()
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["prony_least_squares"].update(card=True, smooth=rule)
    choice = card_choice.card_from_config(
        lt, lE, ShiftFunction.polynomial([0.0]), 20.0, config=config
    )
    m, card = choice.metrics, choice.series
    assert m["route"] == "least_squares" and m["smooth"] == rule
    # a Prony card as any other: positive moduli on descending times, read back unchanged
    assert np.all(card.G > 0) and np.all(np.diff(card.tau) < 0)
    again = PronySeries.from_dict(card.to_dict())
    np.testing.assert_array_equal(again.G, card.G)
    # many terms (5 per decade of the 6-decade curve), yet smoother than the sparse card
    assert m["n_terms"] > m["unsmoothed_n_terms"]
    assert m["card_roughness_log10"] < m["unsmoothed_card_roughness_log10"]
    assert m["prony_rms_log10E"] < 2.0 * SIGMA


def test_smooth_card_of_sweeps_is_fitted_to_storage_and_loss():
    lw = np.linspace(-3.0, 3.0, 121)
    S, L = prony_design(10.0**lw, TAU)
    x = np.concatenate([[E_EQ], E_I])
    rng = np.random.default_rng(7)
    sweeps = pd.DataFrame(
        {
            "log10_omega_reduced": lw,
            "log10_storage": np.log10(S @ x) + rng.normal(0, SIGMA, lw.size),
            "log10_loss": np.log10(L @ x) + rng.normal(0, SIGMA, lw.size),
        }
    )
    lt = -lw[::-1]
    lE = np.log10(E_EQ + np.exp(-(10.0 ** lt[:, None]) / TAU[None, :]) @ E_I)
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["prony_least_squares"].update(card=True, smooth="gcv")
    choice = card_choice.card_from_config(
        lt, lE, ShiftFunction.polynomial([0.0]), 20.0, config=config, master_frequency=sweeps
    )
    m = choice.metrics
    assert m["smooth"] == "gcv" and m["fit_to"] == "both"
    # fitted to E' and E'' pooled at their noise SIGMA: within 30 % above it
    assert m["smooth_rms_log10_fitted"] < 1.3 * SIGMA
    assert np.all(choice.series.G > 0)
    assert m["card_roughness_log10"] <= m["unsmoothed_card_roughness_log10"]
