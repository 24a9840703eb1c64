"""Kramers-Kronig and superposition checks on synthetic sweeps and pyvisco's master curve."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from smpvisco.identification.kramers_kronig import kramers_kronig_check, prony_design
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.superposition import (
    adjacent_mismatch,
    isotherm_residuals,
    shifted,
    superposition_warning,
    van_gurp_palmen,
    vgp_mismatch,
)

PYVISCO = Path(__file__).parent / "data" / "pyvisco"
# A broad relaxation: 25 terms, 2 per decade, E_i from a log-normal spectrum, E_eq 5 MPa.
TAU = 10.0 ** np.arange(6.0, -6.5, -0.5)
E_I = 300.0 * np.exp(-0.5 * (np.log10(TAU) / 3.0) ** 2)
E_EQ = 5.0


def moduli(log10_omega):
    S, L = prony_design(10.0**log10_omega, TAU)
    x = np.concatenate([[E_EQ], E_I])
    return S @ x, L @ x


def test_consistent_prony_data_pass():
    lw = np.linspace(-4.0, 4.0, 81)
    s, l_ = moduli(lw)
    check = kramers_kronig_check(lw, np.log10(s), np.log10(l_))
    assert check["consistent"] and check["warning"] is None
    # the data are a Prony series on a grid the fit's 3/decade grid does not contain: the
    # fits reach ~1e-3 and the predictions stay within a few 1e-3 in the interior
    assert check["from_storage"]["predicted_interior_rms_log10"] < 0.01
    assert check["from_loss"]["predicted_interior_rms_log10"] < 0.01


def test_loss_scaled_by_three_is_inconsistent():
    lw = np.linspace(-4.0, 4.0, 81)
    s, l_ = moduli(lw)
    check = kramers_kronig_check(lw, np.log10(s), np.log10(3.0 * l_))
    assert not check["consistent"]
    # E' predicts the true E'': log10 3 = 0.48 decades below the scaled one
    assert check["from_storage"]["predicted_bias_log10"] == pytest.approx(-np.log10(3.0), abs=0.05)
    assert "not Kramers-Kronig consistent" in check["warning"]


def test_pyvisco_user_master_is_flagged_inconsistent():
    frame = pd.read_csv(PYVISCO / "freq_user_master.csv", skiprows=[1], skipinitialspace=True)
    lw = np.log10(2 * np.pi * frame["f"].to_numpy(float))
    check = kramers_kronig_check(
        lw, np.log10(frame["E_stor"].to_numpy(float)), np.log10(frame["E_loss"].to_numpy(float))
    )
    # measured independently beforehand: E' alone to 0.006, its E'' 0.45 decades off
    assert check["from_storage"]["fit_rms_log10"] < 0.02
    assert check["from_storage"]["predicted_rms_log10"] > 0.2
    assert not check["consistent"]


def sweeps(shift, temperatures, offsets=None):
    """Isothermal 0.1-100 Hz sweeps of the Prony material under ``shift``."""
    rows = []
    lw_meas = np.log10(2 * np.pi * np.logspace(-1, 2, 13))
    for k, T in enumerate(temperatures):
        s, l_ = moduli(lw_meas + float(shift.log10a(T)))
        if offsets and k in offsets:
            l_ = l_ * offsets[k]
        for w, si, li in zip(10.0**lw_meas, s, l_, strict=True):
            rows.append((f"T{T:g}", T, w, si, li))
    return pd.DataFrame(
        rows, columns=["segment", "temperature_C", "omega_rad_s", "storage_MPa", "loss_MPa"]
    )


WLF = ShiftFunction.wlf(10.0, 80.0, 50.0)
TEMPS = np.arange(20.0, 81.0, 5.0)


def true_factors(frame):
    return {f"T{T:g}": float(WLF.log10a(T)) for T in TEMPS}


def test_true_factors_superpose_and_wrong_ones_are_named():
    frame = sweeps(WLF, TEMPS)
    good = adjacent_mismatch(shifted(frame, true_factors(frame)))
    # log-log linear interpolation between points 0.25 decade apart: curvature error
    # h^2/8 |y''| ~ 1e-3 on this smooth material
    assert good[["rms_log10_storage", "rms_log10_loss"]].to_numpy().max() < 5e-3
    assert superposition_warning(isotherm_residuals(shifted(frame, true_factors(frame)))) is None
    wrong = true_factors(frame)
    wrong["T50"] += 0.8
    bad = adjacent_mismatch(shifted(frame, wrong))
    assert bad["rms_log10_loss"].mean() > 5 * good["rms_log10_loss"].mean()
    message = superposition_warning(isotherm_residuals(shifted(frame, wrong)))
    assert message is not None and "T50 (50.0 degC)" in message


def test_van_gurp_palmen_collapses_for_a_simple_material_only():
    simple = vgp_mismatch(van_gurp_palmen(sweeps(WLF, TEMPS)))
    assert np.nanmax(simple["rms_deg"]) < 0.2
    # one isotherm's E'' 1.5 x too large: its phase angle is off by degrees at equal |E*|
    complexish = vgp_mismatch(van_gurp_palmen(sweeps(WLF, TEMPS, offsets={6: 1.5})))
    assert np.nanmax(complexish["rms_deg"]) > 10 * np.nanmax(simple["rms_deg"])


def test_warning_relative_to_each_sweeps_own_noise():
    frame = sweeps(WLF, TEMPS)
    wrong = true_factors(frame)
    wrong["T50"] += 0.8
    residuals = isotherm_residuals(shifted(frame, wrong))
    quiet = {s: 1.0 for s in residuals["segment"]}  # noise larger than any distance
    assert superposition_warning(residuals, quiet) is None
    tight = {s: 0.001 for s in residuals["segment"]}
    assert "T50 (50.0 degC)" in superposition_warning(residuals, tight)


def test_figures_draw_the_checks():
    from smpvisco.reporting.consistency_plots import (
        kramers_kronig_figure,
        van_gurp_palmen_figure,
    )

    lw = np.linspace(-4.0, 4.0, 41)
    s, l_ = moduli(lw)
    check = kramers_kronig_check(lw, np.log10(s), np.log10(l_))
    fig = kramers_kronig_figure(lw, np.log10(s), np.log10(l_), check)
    assert [len(ax.lines) for ax in fig.axes] == [2, 2]
    frame = sweeps(WLF, TEMPS)
    fig = van_gurp_palmen_figure(
        van_gurp_palmen(frame), isotherm_residuals(shifted(frame, true_factors(frame)))
    )
    assert len(fig.axes[0].lines) == TEMPS.size


def test_consistency_record_and_report_section():
    from smpvisco.identification.consistency import consistency_checks
    from smpvisco.reporting.consistency_section import consistency_section

    frame = sweeps(WLF, TEMPS)
    wrong = true_factors(frame)
    wrong["T50"] += 0.8
    record, arrays = consistency_checks(shifted(frame, wrong))
    assert record["domain"] == "frequency" and "kramers_kronig" in record
    assert any("T50 (50.0 degC)" in w for w in record["warnings"])
    html = consistency_section(record, {})
    assert "Warning" in html and "alone" in html  # the Kramers-Kronig table is shown
    good, _ = consistency_checks(shifted(frame, true_factors(frame)))
    assert good["warnings"] == [] and good["kramers_kronig"]["consistent"]


def test_storage_only_sweeps_skip_the_checks_that_need_the_loss():
    from smpvisco.identification.consistency import consistency_checks

    frame = shifted(sweeps(WLF, TEMPS), true_factors(None))
    frame["log10_loss"] = np.nan
    record, arrays = consistency_checks(frame)
    assert record["channels"] == ["log10_storage"]
    assert "kramers_kronig" not in record and "van_gurp_palmen" not in arrays
