"""The frequency card: fitted to E' and E'' jointly or one alone, N chosen on the points."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from smpvisco.core.errors import InputError
from smpvisco.identification.frequency_card import frequency_card
from smpvisco.identification.kramers_kronig import prony_design
from smpvisco.identification.shift.function import ShiftFunction

TAU = 10.0 ** np.arange(4.0, -4.5, -0.5)
E_I = 80.0 * np.exp(-0.5 * (np.log10(TAU) / 2.0) ** 2)
E_EQ = 3.0
SIGMA = 0.005
CARRIER = SimpleNamespace(
    series=SimpleNamespace(
        shift=ShiftFunction.wlf(10.0, 80.0, 50.0), T_ref=50.0, nu_r=0.5, nu_g=0.35
    )
)


def master(seed=2, loss=True):
    lw = np.linspace(-3.0, 3.0, 90)
    S, L = prony_design(10.0**lw, TAU)
    x = np.concatenate([[E_EQ], E_I])
    rng = np.random.default_rng(seed)
    frame = pd.DataFrame(
        {
            "segment": np.repeat([f"s{k}" for k in range(6)], 15),
            "temperature_C": np.repeat(np.arange(6.0), 15),
            "log10_omega_reduced": lw,
            "log10_storage": np.log10(S @ x) + rng.normal(0, SIGMA, lw.size),
            "log10_loss": np.log10(L @ x) + rng.normal(0, SIGMA, lw.size),
        }
    )
    if not loss:
        frame["log10_loss"] = np.nan
    return frame


def card(frame, margin_decades=1.0, **section):
    # a grid one decade beyond the window on each side holds the truth's outer terms
    log10_t = -frame["log10_omega_reduced"].to_numpy()
    section = {"n_terms": "auto", **section}
    return frequency_card(CARRIER, frame, log10_t, section=section, margin_decades=margin_decades)


def test_storage_alone_implies_the_measured_loss():
    result = card(master(), fit_to="storage", auto={"criterion": "discrepancy"})
    assert result.fit_to == "storage"
    assert result.fit.rms_log10_storage < 1.5 * SIGMA
    # E'' is not fitted: what the card implies matches the measured one to a few noise
    # levels (E'' from E' amplifies the noise, ~ its slope)
    assert result.fit.rms_log10_loss < 0.05


def test_discrepancy_stops_at_the_measured_noise():
    result = card(master(), auto={"criterion": "discrepancy", "max_per_decade": 3.0})
    assert result.reached_noise
    rms = dict(result.rms_curve)
    assert rms[result.n_terms] <= 1.1 * result.noise_log10
    assert result.n_terms < max(rms)


def test_storage_only_data_are_fitted_to_storage_and_loss_fit_needs_both():
    result = card(master(loss=False))
    assert result.fit_to == "storage" and np.isnan(result.fit.rms_log10_loss)
    assert result.record()["rms_log10_loss"] is None
    with pytest.raises(InputError, match="fit_to"):
        card(master(loss=False), fit_to="loss")


def test_unreachable_target_takes_the_plateau_not_the_largest_n():
    frame = master()
    frame["log10_loss"] += np.log10(2.0)  # E'' twice too large: no series fits both
    result = card(frame, auto={"target_rms_log10E": 1e-4})
    rms = np.array([r for _, r in result.rms_curve])
    assert result.n_terms < result.rms_curve[-1][0]
    assert dict(result.rms_curve)[result.n_terms] <= 1.05 * rms.min()
