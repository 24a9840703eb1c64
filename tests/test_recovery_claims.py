"""Tests of the claim metrics (claims 4-7) on synthetic frames with known answers.

The synthetic curves are piecewise linear with kinks on the sampling grids, so linear
interpolation reproduces them exactly and the expected temperatures follow by hand.
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from smpvisco.analysis.checks.tolerances import read_metric
from smpvisco.analysis.claims.recovery_claims import (
    activation_order,
    distribution_shape,
    dual_claim,
    evaluate_claims,
    flat_metrics,
    multi_stage_claim,
    n_study_summary,
    run_comparison,
    run_metrics,
    strain_gap,
    stress_distribution_claim,
)
from smpvisco.mechanics.uniaxial import UniaxialResult

# Piecewise-linear data reproduced by linear interpolation: only round-off remains.
EXACT = 1e-9


def frame(time, strain, temperature=None, segment="s", kind="hold"):
    n = len(time)
    return pd.DataFrame(
        {
            "time_s": np.asarray(time, float),
            "temperature_C": np.full(n, 40.0) if temperature is None else temperature,
            "strain": np.asarray(strain, float),
            "segment": segment if not isinstance(segment, str) else [segment] * n,
            "segment_kind": kind if not isinstance(kind, str) else [kind] * n,
        }
    )


# --------------------------------------------------------------------------- strain gap


def test_strain_gap_sees_a_bump_between_the_nodes_of_one_run():
    ta = np.arange(0.0, 11.0)
    tb = np.arange(0.0, 12.01, 0.5)  # runs past the end of a: ignored there
    bump = np.clip(0.03 - 0.06 * np.abs(tb - 4.5), 0.0, None)  # 0.03 at t = 4.5 only
    b_strain = 0.01 * tb + bump + np.where(tb > 10.0, 1.0, 0.0)
    a, b = frame(ta, 0.01 * ta), frame(tb, b_strain)
    # t = 4.5 is a node of b only: evaluating on a's nodes alone would find 0
    assert strain_gap(a, b) == pytest.approx(0.03, abs=EXACT)
    assert strain_gap(b, a) == pytest.approx(0.03, abs=EXACT)


def recovery_frame(T_shift=0.0, eps_fixed=0.4, n=261):
    """Stretch, unload, then heating 40 -> 170 degC with R = (T - 40 - T_shift) / 100."""
    T = np.linspace(40.0, 170.0, n)
    R = np.clip((T - 40.0 - T_shift) / 100.0, 0.0, 1.0)
    time = np.concatenate([[0.0, 100.0, 160.0], 200.0 + 60.0 * (T - 40.0)])
    temperature = np.concatenate([[40.0, 40.0, 40.0], T])
    strain = np.concatenate([[0.0, 0.5, eps_fixed], eps_fixed * (1.0 - R)])
    segment = ["initial", "stretch", "unload"] + ["recover"] * n
    kind = ["initial", "strain_ramp", "release"] + ["temperature_ramp"] * n
    return frame(time, strain, temperature, segment, kind)


def test_run_comparison_and_convergence_block():
    a, b = recovery_frame(), recovery_frame(T_shift=2.0)
    result = UniaxialResult(frame=a, n_steps=10, wall_time_s=0.5)
    fine = UniaxialResult(frame=b, n_steps=20, wall_time_s=1.0)
    metrics = run_metrics(result, fine, fine_step_factor=0.5)
    # R = (T - 40)/100 crosses 10, 50, 90 % at 50, 90, 130 degC; b 2 degC later
    assert metrics["T_recovery_10_C"] == pytest.approx(50.0, abs=EXACT)
    conv = metrics["convergence"]
    for level in (10, 50, 90):
        assert conv[f"delta_T_recovery_{level}_C"] == pytest.approx(-2.0, abs=EXACT)
    # the strain lags by eps_fixed * 2/100 on the common slope
    assert conv["max_abs_strain_difference"] == pytest.approx(0.4 * 0.02, abs=EXACT)
    assert conv["max_abs_strain_difference_recovery"] == pytest.approx(0.008, abs=EXACT)
    assert conv["n_steps_fine"] == 20 and conv["step_factor_fine"] == 0.5
    assert metrics["n_steps"] == 10
    same = run_comparison(a, a, metrics, metrics)
    assert same["max_abs_strain_difference"] == 0.0


# --------------------------------------------------------------------------- claim 4


def test_activation_order_sorts_by_programming_temperature():
    out = activation_order({155.0: 116.0, 85.0: 56.0, 120.0: 74.0})
    assert out["programming_C"] == [85.0, 120.0, 155.0]
    assert out["activation_C"] == [56.0, 74.0, 116.0]
    assert out["increases_with_programming"] is True
    assert (
        activation_order({155.0: 70.0, 85.0: 56.0, 120.0: 74.0})["increases_with_programming"]
        is False
    )
    assert (
        activation_order({155.0: np.nan, 85.0: 56.0, 120.0: 74.0})["increases_with_programming"]
        is False
    )


# --------------------------------------------------------------------------- claim 5


def log_normal(x, mu, sd):
    return np.exp(-0.5 * ((x - mu) / sd) ** 2)


def test_distribution_shape_of_a_sampled_log_normal():
    x = np.linspace(10.0, -20.0, 61)  # descending like tau_i, 0.5-decade spacing
    mu, sd = -3.3, 2.0  # peak between grid points
    shape = distribution_shape(x, 7.0 * log_normal(x, mu, sd))
    # the parabola through ln w is exact for a Gaussian in x
    assert shape["peak_log10_tau"] == pytest.approx(mu, abs=EXACT)
    assert shape["peak_log10_tau_grid"] == pytest.approx(-3.5)
    # sums of a Gaussian sampled at h = sd/4 equal its integrals to ~exp(-2 pi^2 (sd/h)^2)
    assert shape["centroid_log10_tau"] == pytest.approx(mu, abs=EXACT)
    assert shape["sd_decades"] == pytest.approx(sd, abs=EXACT)
    # cell-spread quantiles: O(h^2) midpoint and interpolation errors in the cumulative
    # (~2e-3 each) over the density at the deciles (0.088 per decade): ~0.03 decades
    assert shape["interdecile_decades"] == pytest.approx(2 * 1.2815515655 * sd, abs=0.05)


def test_distribution_peak_at_the_end_of_the_grid_is_the_grid_point():
    x = np.linspace(0.0, -10.0, 21)
    shape = distribution_shape(x, np.exp(x))  # largest weight at x = 0, the first point
    assert shape["peak_log10_tau"] == 0.0


def test_stress_distribution_claim_orders_and_compares_widths():
    x = np.linspace(16.0, -40.0, 225)  # 6 sd either side of the spectrum: no truncation
    tau = 10.0**x
    spectrum = log_normal(x, -12.0, 4.5)
    stresses = {85.0: (-8.0, 3.0), 120.0: (-2.0, 1.8), 155.0: (2.5, 1.0)}
    dists = {Td: (tau, log_normal(x, mu, sd)) for Td, (mu, sd) in stresses.items()}
    out = stress_distribution_claim(dists, tau, spectrum)
    assert out["per_programming"]["120"]["peak_log10_tau"] == pytest.approx(-2.0, abs=EXACT)
    assert out["spectrum"]["sd_decades"] == pytest.approx(4.5, abs=1e-6)
    assert out["peak_log10_tau_increases_with_programming"] is True
    assert out["narrower_than_spectrum_sd_decades"] is True
    assert out["narrower_than_spectrum_interdecile_decades"] is True

    dists[120.0] = (tau, log_normal(x, -9.0, 1.8))  # peak below that of 85 degC
    dists[155.0] = (tau, log_normal(x, 2.5, 5.0))  # wider than the spectrum
    out = stress_distribution_claim(dists, tau, spectrum)
    assert out["peak_log10_tau_increases_with_programming"] is False
    assert out["narrower_than_spectrum_sd_decades"] is False


# --------------------------------------------------------------------------- claim 6


def multi_stage_frame(R_points, eps_fixed=0.5):
    """Unload, then segments (name, kind, duration, R at its end), 11 rows each."""
    time, temperature, strain, segment, kind = [0.0], [40.0], [eps_fixed], ["unload"], ["release"]
    T = 40.0
    R0 = 0.0
    for name, seg_kind, duration, T_end, R1 in R_points:
        s = np.linspace(0.1, 1.0, 10)
        time += list(time[-1] + duration * s)
        temperature += list(T + (T_end - T) * s)
        strain += list(eps_fixed * (1.0 - (R0 + (R1 - R0) * s)))
        segment += [name] * 10
        kind += [seg_kind] * 10
        T, R0 = T_end, R1
    return frame(time, strain, np.array(temperature), segment, kind)


STAGES = [
    ("hold_40", "hold", 1200.0, 40.0, 0.01),
    ("heat_100", "temperature_ramp", 1200.0, 100.0, 0.10),
    ("hold_100", "hold", 1200.0, 100.0, 0.12),
    ("heat_120", "temperature_ramp", 400.0, 120.0, 0.30),
    ("hold_120", "hold", 1200.0, 120.0, 0.31),
]


def test_multi_stage_claim_gains_and_rates():
    out = multi_stage_claim(multi_stage_frame(STAGES))
    assert [h["segment"] for h in out["holds"]] == ["hold_40", "hold_100", "hold_120"]
    assert out["recovery_end"] == pytest.approx([0.01, 0.12, 0.31], abs=EXACT)
    assert out["recovery_during_hold"] == pytest.approx([0.01, 0.02, 0.01], abs=EXACT)
    hold_100 = out["holds"][1]
    assert hold_100["rate_in_hold_per_s"] == pytest.approx(0.02 / 1200.0, rel=1e-9)
    assert hold_100["rate_in_preceding_ramp_per_s"] == pytest.approx(0.09 / 1200.0, rel=1e-9)
    assert out["holds"][0]["rate_in_preceding_ramp_per_s"] is None  # follows the unloading
    assert out["all_holds_gain"] and out["partial_before_last"]
    assert out["recovery_end_increases"] and out["hold_rate_below_ramp_rate"]


def test_multi_stage_claim_flags_what_breaks_the_claim():
    stages = list(STAGES)
    stages[2] = ("hold_100", "hold", 1200.0, 100.0, 0.005)  # strain creeps back in the hold
    out = multi_stage_claim(multi_stage_frame(stages))
    assert not out["all_holds_gain"] and not out["recovery_end_increases"]
    stages = list(STAGES)
    stages[2] = ("hold_100", "hold", 10.0, 100.0, 1.0)  # full recovery before the last hold
    stages[4] = ("hold_120", "hold", 1200.0, 120.0, 1.01)
    stages[3] = ("heat_120", "temperature_ramp", 400.0, 120.0, 1.005)
    out = multi_stage_claim(multi_stage_frame(stages))
    assert not out["partial_before_last"]
    assert not out["hold_rate_below_ramp_rate"]  # 0.88/10 s in the hold beats the ramp


# --------------------------------------------------------------------------- claim 7


def heating_frame(strain_of_T):
    T = np.arange(40.0, 170.01, 0.5)
    eps = strain_of_T(T)
    time = np.concatenate([[0.0], 60.0 + 60.0 * (T[1:] - 40.0)])
    segment = ["unload"] + ["recover"] * (T.size - 1)
    kind = ["release"] + ["temperature_ramp"] * (T.size - 1)
    return frame(time, eps, T, segment, kind)


def base(T):
    return np.interp(T, [40.0, 60.0, 160.0], [0.6, 0.6, 0.0])


def dual_frames():
    # A vs B: equal to 80, then |A - B| = 0.002 (T - 80) up to 0.06 at 110, back to 0 at 140
    tri = np.interp
    A = heating_frame(base)
    B = heating_frame(lambda T: base(T) - tri(T, [40.0, 80.0, 110.0, 140.0], [0, 0, 0.06, 0]))
    # C vs A: 0.05 apart at first, closing to 0 between 100 and 120 degC
    C = heating_frame(lambda T: base(T) + tri(T, [40.0, 100.0, 120.0], [0.05, 0.05, 0.0]))
    return {"A": A, "B": B, "C": C}


def test_dual_claim_with_both_measures():
    out = dual_claim(
        dual_frames(),
        separation_pair=["A", "B"],
        merge_pair=["C", "A"],
        threshold=0.01,
        paper_separation_C=80.0,
        paper_merge_C=130.0,
        reference_metrics={"T_recovery_10_C": 74.0, "T_recovery_90_C": 118.0},
    )
    s = out["strain"]
    assert s["separation_C"] == pytest.approx(85.0, abs=1e-6)  # 0.002 (T - 80) = 0.01
    assert s["separation_pair"]["merge_C"] == pytest.approx(135.0, abs=1e-6)
    assert s["separation_pair"]["max_difference"] == pytest.approx(0.06, abs=EXACT)
    assert s["separation_pair"]["T_max_difference_C"] == pytest.approx(110.0, abs=1e-6)
    assert s["merge_C"] == pytest.approx(116.0, abs=1e-6)  # 0.05 - 0.0025 (T - 100) = 0.01
    assert s["merge_pair"]["separation_C"] == pytest.approx(40.0)  # apart from the start
    assert s["separation_pair_coincides_at_first"] and s["separation_pair_separates"]
    assert s["merge_pair_differs_then_merges"] and s["separation_below_merge"]
    # recovered strain removes C's initial offset: C then parts from A at 104 degC
    # (0.0025 (T - 100) = 0.01) and ends 0.05 apart, so it never merges
    r = out["recovered_strain"]
    assert r["merge_pair"]["separation_C"] == pytest.approx(104.0, abs=1e-6)
    assert np.isnan(r["merge_C"]) and not r["merge_pair_differs_then_merges"]
    assert r["separation_C"] == pytest.approx(85.0, abs=1e-6)  # A, B start equal
    assert out["reference_activation_C"] == 74.0 and out["reference_full_recovery_C"] == 118.0
    assert out["paper_separation_C"] == 80.0


def test_dual_claim_sees_curves_that_do_not_coincide_at_first():
    frames = dual_frames()
    out = dual_claim(
        frames,
        separation_pair=["C", "A"],
        merge_pair=["A", "B"],
        threshold=0.01,
        measures=("strain",),
    )
    assert not out["strain"]["separation_pair_coincides_at_first"]
    assert "recovered_strain" not in out


# --------------------------------------------------------------------------- assembly


def test_evaluate_claims_wires_the_cases_and_flat_metrics_are_readable(tmp_path):
    x = np.linspace(8.0, -28.0, 73)
    tau = 10.0**x
    snapshots = {
        case: {"cool": {"tau_s": tau, "branch_axial_stress_MPa": log_normal(x, mu, 1.0)}}
        for case, mu in (("low", -8.0), ("high", 2.0))
    }
    frames = {**dual_frames(), "multi": multi_stage_frame(STAGES)}
    metrics = {
        "low": {"T_recovery_10_C": 56.0, "T_recovery_50_C": 75.0, "T_recovery_90_C": 85.0},
        "high": {"T_recovery_10_C": 116.0, "T_recovery_50_C": 146.0, "T_recovery_90_C": 160.0},
    }
    claims = evaluate_claims(
        frames,
        metrics,
        snapshots,
        spectrum_tau=tau,
        spectrum_G=log_normal(x, -12.0, 4.0),
        programming={"high": 155.0, "low": 85.0},
        multi_stage_case="multi",
        dual=dict(separation_pair=["A", "B"], merge_pair=["C", "A"], threshold=0.01),
        activation_level=0.1,
    )
    assert claims["claim_4"]["cases"] == ["low", "high"]
    assert claims["claim_4"]["activation_C"] == [56.0, 116.0]
    assert claims["claim_4"]["T_recovery_50_C"] == [75.0, 146.0]
    assert claims["claim_5"]["per_programming"]["155"]["peak_log10_tau"] == pytest.approx(2.0)
    assert claims["claim_6"]["recovery_end"][-1] == pytest.approx(0.31)

    gaps = {"A": {"max_abs_strain_difference": 0.002}, "B": {"max_abs_strain_difference": 0.01}}
    conv = {"model": {"A": {"max_abs_strain_difference": 1e-4, "delta_T_recovery_10_C": -0.3}}}
    flat = flat_metrics({"model": claims, "virtual": None}, gaps, conv)
    assert all("." not in key for key in flat)  # the tolerance checks split keys on dots
    assert flat["gap_max_abs_strain_difference"] == 0.01
    assert flat["model_convergence_max_abs_delta_T_C"] == 0.3
    assert flat["model_dual_separation_strain_C"] == pytest.approx(85.0, abs=1e-6)
    (tmp_path / "metrics.json").write_text(json.dumps(flat))
    assert read_metric(tmp_path, "metrics.json", "model_activation_high_C") == 116.0
    assert read_metric(tmp_path, "metrics.json", "model_multi_stage_gain_hold_100") == (
        pytest.approx(0.02)
    )


def test_a_failed_case_fails_the_gap_and_convergence_checks_naming_it(tmp_path):
    """A case whose comparison is NaN (a failed run) makes the worst case NaN: the gated
    metric fails and the check's reason names the case, instead of the case dropping out."""
    from smpvisco.analysis.checks.tolerances import FAIL, PASS, evaluate, load_checks

    gaps = {
        "tme_85": {"max_abs_strain_difference": float("nan")},
        "tme_120": {"max_abs_strain_difference": 0.01},
    }
    conv = {
        "model": {
            "tme_85": {"max_abs_strain_difference": 7e-4},
            "tme_155": {"max_abs_strain_difference": float("nan")},
        }
    }
    flat = flat_metrics({}, gaps, conv)
    assert np.isnan(flat["gap_max_abs_strain_difference"])
    assert flat["gap_max_abs_strain_difference_non_finite_cases"] == ["tme_85"]
    assert flat["model_convergence_max_abs_strain_difference_non_finite_cases"] == ["tme_155"]
    (tmp_path / "results/recovery").mkdir(parents=True)
    (tmp_path / "results/recovery/metrics.json").write_text(json.dumps(flat))
    names = ("recovery_model_vs_truth_gap", "recovery_time_step_convergence")
    checks = [
        c for c in load_checks(Path(__file__).with_name("tolerances.yaml")) if c.name in names
    ]
    frame = evaluate(checks, root=tmp_path)
    assert list(frame["status"]) == [FAIL, FAIL]
    assert "tme_155" in frame["reason"].iloc[0] and "tme_85" in frame["reason"].iloc[1]
    # all cases finite: the worst case, and no list of non-finite cases
    gaps["tme_85"]["max_abs_strain_difference"] = 0.02
    conv["model"]["tme_155"]["max_abs_strain_difference"] = 1e-3
    flat = flat_metrics({}, gaps, conv)
    assert flat["gap_max_abs_strain_difference"] == 0.02
    assert not any(key.endswith("_non_finite_cases") for key in flat)
    (tmp_path / "results/recovery/metrics.json").write_text(json.dumps(flat))
    assert list(evaluate(checks, root=tmp_path)["status"]) == [PASS, PASS]


def test_n_study_summary_takes_the_worst_case_per_n():
    table = pd.DataFrame(
        {
            "n_terms_requested": [5, 5, 20, 20],
            "case": ["a", "b", "a", "b"],
            "max_abs_strain_difference": [0.2, 0.3, 0.01, 0.004],
            "delta_T_recovery_10_C": [-5.0, 1.0, 0.2, -0.1],
            "delta_T_recovery_90_C": [3.0, -7.0, 0.1, 0.3],
        }
    )
    out = n_study_summary(table, "truth")
    assert out["max_abs_strain_difference_N5"] == 0.3
    assert out["max_abs_delta_T_C_N5"] == 7.0
    assert out["max_abs_strain_difference_N20"] == 0.01
    assert out["max_abs_delta_T_C_N20"] == 0.3
    assert out["reference"] == "truth" and out["cases"] == ["a", "b"]
