"""Tests of smpvisco.analysis.uncertainty.strip_bands: the map's protocols, the percentile bands of
replicate strip results, and one strip run per replicate on small cards."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from smpvisco.analysis.uncertainty import strip_bands as sb

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "config.yaml").read_text())


def test_map_protocols_substitute_programming_temperature_and_rate():
    family = CONFIG["protocols"]["temperature_memory"]
    protocols = sb.map_protocols(
        family,
        family="temperature_memory",
        programming=[60.0, 100.0],
        heating_rates=[0.5, 5.0],
        parameter="Td",
        rate_segment="recover",
    )
    assert sorted(protocols) == ["map_100_0.5", "map_100_5", "map_60_0.5", "map_60_5"]
    p = protocols["map_60_0.5"]
    assert p.initial_temperature_C == 60.0
    recover = next(s for s in p.segments if s.name == "recover")
    assert recover.rate_C_per_min == 0.5
    assert p.parameters == {"Td": 60.0, "heating_rate": 0.5}
    # the template itself is left as it was
    assert "cases" in family and family["segments"][-1]["rate_C_per_min"] == 1.0


def test_map_needs_the_rate_segment():
    with pytest.raises(ValueError, match="heat_up"):
        sb.map_protocols(
            CONFIG["protocols"]["temperature_memory"],
            family="temperature_memory",
            programming=[60.0],
            heating_rates=[1.0],
            parameter="Td",
            rate_segment="heat_up",
        )


def replicate(shift: float) -> dict:
    return {
        "cases": {
            "a": {
                "T_recovery_10_C": 50.0 + shift,
                "shape_fixity": 0.5,
                "curve_x": [40.0, 50.0],
                "curve_x_name": "temperature_C",
                "curve_strain": [0.5 - shift / 100, 0.4],
            }
        },
        "separation_C": 80.0 + shift,
    }


def test_strip_bands_are_percentiles_over_replicates():
    bands = sb.strip_bands([replicate(float(s)) for s in range(101)], levels=(0.9,))
    a = bands["cases"]["a"]
    # quantile p of 50 + 0..100 at the position p (101 + 1): 50 + 4.1 and 50 + 95.9
    assert a["T_recovery_10_C"]["lo_90"] == pytest.approx([54.1])
    assert a["T_recovery_10_C"]["hi_90"] == pytest.approx([145.9])
    assert a["curve_strain"]["median"] == pytest.approx([0.0, 0.4])
    assert a["curve_x"] == [40.0, 50.0]
    assert bands["separation_C"]["median"] == pytest.approx([130.0])
    metrics = sb.strip_band_metrics(bands)
    assert metrics["a_T_recovery_10_C"]["median"] == pytest.approx(100.0)
    assert metrics["separation_C"]["hi_90"] == pytest.approx(175.9)


def test_total_strip_bands_widen_by_the_larger_card_error():
    bands = sb.strip_bands([replicate(float(s)) for s in range(101)], levels=(0.9,))
    point, refined, least_squares = replicate(50.0), replicate(49.0), replicate(53.0)
    refined["cases"]["a"]["curve_strain"] = [0.5 - 50.0 / 100 + 0.02, 0.4]
    least_squares.pop("separation_C")  # a pair that did not separate on the other card
    sb.with_total_strip_bands(bands, point, refined=refined, least_squares=least_squares)
    t10 = bands["cases"]["a"]["T_recovery_10_C"]
    # |point - refined| = 1, |point - least squares| = 3: widened by 3 on each side
    assert t10["discretisation_error"] == [1.0] and t10["model_form_error"] == [3.0]
    assert t10["total_lo_90"] == pytest.approx([54.1 - 3.0])
    assert t10["total_hi_90"] == pytest.approx([145.9 + 3.0])
    assert t10["card"] == [100.0]
    curve = bands["cases"]["a"]["curve_strain"]
    # per element: the first point by the least-squares 0.03 (refined: 0.02), the second by 0
    assert curve["total_error"] == pytest.approx([0.03, 0.0])
    sep = bands["separation_C"]
    # the missing value leaves the other route's error, not zero
    assert sep["discretisation_error"] == [1.0] and np.isnan(sep["model_form_error"][0])
    assert sep["total_error"] == [1.0]
    assert sb.strip_band_metrics(bands)["a_T_recovery_10_C"]["total_hi_90"] == pytest.approx(148.9)


def test_without_a_model_form_reference_the_total_widens_by_the_discretisation_alone():
    """A least-squares card has no model-form reference (bootstrap.reference_cards): its
    total band is the noise band widened by |card - refined card| only, and the entries say
    that the model-form error is absent rather than zero."""
    bands = sb.strip_bands([replicate(float(s)) for s in range(101)], levels=(0.9,))
    point, refined = replicate(50.0), replicate(48.0)
    refined["cases"]["a"]["curve_strain"] = [0.5 - 50.0 / 100 + 0.02, 0.4]
    sb.with_total_strip_bands(bands, point, refined=refined, least_squares=None)
    t10 = bands["cases"]["a"]["T_recovery_10_C"]
    assert t10["discretisation_error"] == [2.0] and t10["model_form_error"] is None
    assert t10["total_error"] == [2.0]
    assert t10["total_lo_90"] == pytest.approx([t10["lo_90"][0] - 2.0])
    assert t10["total_hi_90"] == pytest.approx([t10["hi_90"][0] + 2.0])
    curve = bands["cases"]["a"]["curve_strain"]
    assert curve["total_error"] == pytest.approx([0.02, 0.0]) and curve["model_form_error"] is None
    assert bands["separation_C"]["total_error"] == [2.0]
    metrics = sb.strip_band_metrics(bands)["a_T_recovery_10_C"]
    assert metrics["model_form_error"] is None
    assert metrics["total_hi_90"] == pytest.approx(t10["hi_90"][0] + 2.0)
    # the same numbers as a staircase whose model-form error is never the larger one
    staircase = sb.strip_bands([replicate(float(s)) for s in range(101)], levels=(0.9,))
    sb.with_total_strip_bands(staircase, point, refined=refined, least_squares=replicate(49.0))
    for key in ("total_lo_90", "total_hi_90", "discretisation_error"):
        assert staircase["cases"]["a"]["T_recovery_10_C"][key] == t10[key]


def test_map_with_bands_adds_interval_columns():
    point = [{"programming_C": 60.0, "T_recovery_10_C": 45.0, "shape_fixity": 0.2}]
    replicates = [[{**point[0], "T_recovery_10_C": 40.0 + k}] for k in range(11)]
    (row,) = sb.map_with_bands(point, replicates, levels=(0.9,))
    assert row["T_recovery_10_C"] == 45.0  # the point estimate stays the value
    # 11 values: the positions 0.6 and 11.4 of p (11 + 1) lie outside, the band stops at
    # the extreme values
    assert row["T_recovery_10_C_lo_90"] == pytest.approx(40.0)
    assert row["T_recovery_10_C_hi_90"] == pytest.approx(50.0)
    assert "T_recovery_10_C_total_lo_90" not in row  # no other cards: noise band only
    refined = [{**point[0], "T_recovery_10_C": 44.0}]
    least_squares = [{**point[0], "T_recovery_10_C": 45.5}]
    (row,) = sb.map_with_bands(
        point, replicates, levels=(0.9,), refined=refined, least_squares=least_squares
    )
    assert row["T_recovery_10_C_discretisation_error"] == pytest.approx(1.0)
    assert row["T_recovery_10_C_model_form_error"] == pytest.approx(0.5)
    assert row["T_recovery_10_C_total_lo_90"] == pytest.approx(39.0)
    assert row["T_recovery_10_C_total_hi_90"] == pytest.approx(51.0)
    # no model-form reference (a least-squares card): no model-form column, the total band
    # widened by the discretisation error alone
    (row,) = sb.map_with_bands(point, replicates, levels=(0.9,), refined=refined)
    assert "T_recovery_10_C_model_form_error" not in row
    assert row["T_recovery_10_C_discretisation_error"] == pytest.approx(1.0)
    assert row["T_recovery_10_C_total_lo_90"] == pytest.approx(row["T_recovery_10_C_lo_90"] - 1.0)
    assert row["T_recovery_10_C_total_hi_90"] == pytest.approx(row["T_recovery_10_C_hi_90"] + 1.0)


def small_card(G: float) -> dict:
    return {
        "T_ref": 100.0,
        "shift": {"kind": "wlf", "T_ref": 100.0, "C1": 10.0, "C2": 50.0},
        "tau": [1e2, 1e-2],
        "E": [3 * G, 3 * G],
        "G": [G, G],
        "E_eq": 3.0,
        "G_eq": 1.0,
        "E_glassy": 3.0 + 6 * G,
        "E_neq": 6 * G,
        "kappa": 1000.0,
        "nu_r": 0.5,
        "nu_g": 0.35,
    }


@pytest.mark.slow
def test_identical_cards_give_a_zero_width_band():
    protocol = {
        "tme": {
            "initial_temperature_C": 100.0,
            "segments": [
                {
                    "name": "stretch",
                    "kind": "strain_ramp",
                    "strain_target": 0.1,
                    "duration_s": 10.0,
                },
                {
                    "name": "cool",
                    "kind": "temperature_ramp",
                    "control": "strain",
                    "temperature_target_C": 60.0,
                    "rate_C_per_min": 10.0,
                },
                {"name": "unload", "kind": "release", "duration_s": 10.0},
                {
                    "name": "recover",
                    "kind": "temperature_ramp",
                    "control": "force",
                    "temperature_target_C": 130.0,
                    "rate_C_per_min": 10.0,
                },
            ],
        }
    }
    from smpvisco.mechanics.protocols import protocols_from_config

    settings = {"step_control": {}, "metrics": CONFIG["recovery"]["metrics"]}
    protocols = protocols_from_config(protocol)
    runs = [sb.strip_predictions(small_card(10.0), protocols, settings) for _ in range(3)]
    bands = sb.strip_bands(runs, levels=(0.9,))
    curve = bands["cases"]["tme"]["curve_strain"]
    assert np.array_equal(curve["lo_90"], curve["hi_90"])
    # a stiffer viscous part fixes more strain: the curve of another card differs
    other = sb.strip_predictions(small_card(40.0), protocols, settings)
    assert other["cases"]["tme"]["shape_fixity"] > runs[0]["cases"]["tme"]["shape_fixity"]


def test_least_squares_card_references_are_its_route_on_four_times_the_terms():
    """The strip bands, the map and the membrane bands take the references of the card's
    route (bootstrap.reference_cards_of_run -> reference_cards): for a least-squares card,
    the least-squares card on a grid of 4 N terms (tau not refined) and no model-form
    reference. Checked on a master curve of a known two-plateau relaxation: the reference
    has 4 N log-uniform times and fits the curve better than the N-term card it refines
    (a finer grid fits at least as well; its discretisation error is what it is for)."""
    from smpvisco.analysis.uncertainty import card_references
    from smpvisco.identification.chain import least_squares_card_of_route
    from smpvisco.identification.shift.function import ShiftFunction
    from smpvisco.identification.spectrum import fit_log_polynomial

    log10_t = np.linspace(-4.0, 6.0, 201)
    t = 10.0**log10_t
    # relaxation from 1000 to 3 MPa over a broad spectrum, with a second small step
    tau = 10.0 ** np.linspace(-4.0, 6.0, 60)
    weights = np.exp(-0.5 * ((np.log10(tau) - 1.0) / 1.5) ** 2)
    weights += 0.05 * np.exp(-0.5 * ((np.log10(tau) - 4.5) / 0.4) ** 2)
    E = 3.0 + 997.0 * (weights / weights.sum()) @ np.exp(-t[None, :] / tau[:, None])
    log10_E = np.log10(E)
    shift = ShiftFunction.from_dict({"kind": "wlf", "C1": 10.0, "C2": 50.0, "T_ref": 100.0})
    master = (log10_t, log10_E, shift, fit_log_polynomial(log10_t, log10_E, 7))
    config = {
        **CONFIG,
        "mastercurve": {**CONFIG["mastercurve"], "T_ref": 100.0},
        "prony_least_squares": {**CONFIG["prony_least_squares"], "card": True, "n_terms": 6},
    }
    refs = card_references.reference_cards(master, config, 4, least_squares=True, n_terms_grid=6)
    assert refs.model_form is None and refs.as_dicts()["least_squares"] is None
    assert refs.notes["card_route"] == "least_squares"
    assert refs.notes["model_form_reference"].startswith("none")
    refined = refs.refined
    assert len(refined.tau) == 24
    spacing = np.diff(np.log10(refined.tau))
    assert np.allclose(spacing, spacing[0])  # the grid, not refined times
    assert refs.as_dicts()["refined"] == refined.to_dict()
    card, n_grid = least_squares_card_of_route(
        (log10_t, log10_E), shift, config, poly=master[3], source="card"
    )
    assert n_grid == 6

    def rms(series):
        return np.sqrt(np.mean((np.log10(series.relaxation_modulus(t)) - log10_E) ** 2))

    assert rms(refined) < rms(card)
