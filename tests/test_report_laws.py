"""The report lists every shift law's parameters from shift_fit.json, paper layer or not."""

from __future__ import annotations

from smpvisco.reporting.law_rows import law_parameter_rows as _law_parameter_rows

SHIFT_FIT = {
    "polynomial": {"kind": "polynomial", "coefficients": [1e-5, -2e-3, -0.1, 4.0]},
    "wlf": {"kind": "wlf", "C1": 1.6e15, "C2": 6.8e15, "T_ref": 40.0},
    "piecewise": {
        "kind": "piecewise",
        "T_g": 52.3,
        "Ea": 2.5e5,
        "C1": 12.0,
        "C2": 70.0,
        "T_ref": 40,
    },
    "arrhenius": None,
    "selected": "piecewise",
    "fits": {
        "polynomial": {"rms_log10a": 0.3, "aicc": 10.0},
        "wlf": {"rms_log10a": 0.4, "aicc": 12.0},
        "piecewise": {"rms_log10a": 0.03, "aicc": -40.0},
        "arrhenius": None,
    },
    "selection": {"degenerate": {"wlf": "degenerate WLF: C2 beyond the span"}},
}


def test_every_law_shows_its_parameters_and_the_degenerate_one_is_marked():
    rows = {r["quantity"]: r for r in _law_parameter_rows(SHIFT_FIT)}
    assert "c3 = " in rows["polynomial law parameters"]["ours"]
    assert "T_g [degC] = 52.3" in rows["piecewise law parameters"]["ours"]
    assert "selected" in rows["piecewise law parameters"]["note"]
    assert "left out of best" in rows["wlf law parameters"]["note"]
    assert rows["arrhenius law parameters"]["ours"] == "not fitted"


def test_no_shift_fit_gives_no_rows():
    assert _law_parameter_rows({}) == []


def test_frequency_card_rows_show_the_noise_and_roughness():
    from smpvisco.reporting.figure_numbers import _measured_fit_rows

    assert _measured_fit_rows({}) == []
    rows = _measured_fit_rows(
        {
            "n_terms_noise_log10": 0.048,
            "n_terms_reached_noise": False,
            "roughness_log10": 0.25,
            "frequency_rms_log10_storage": 0.01,
            "frequency_rms_log10_loss": 0.08,
            "fitted_to": "storage and loss moduli jointly",
        }
    )
    assert [r["ours"] for r in rows][1:] == [0.048, 0.25]
    assert "plateau" in rows[1]["note"]
