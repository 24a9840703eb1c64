"""Tests of smpvisco.identification.shift (time domain) against segments built from a
closed-form E(t) at known shifts.

Truth: E(t) = E_inf + sum_k E_k exp(-t / tau_k), tau_k every half decade from 1e-16 to
1e6 s with log-normal weights (a relaxation over ~15 decades), shifted by a known
log10 a(T) of polynomial or WLF shape.  Segments are sampled like the ingest output:
log-uniform at 20 points per decade from 10 s to 1000 s.
"""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from smpvisco.core.errors import InputError
from smpvisco.identification.dataset import load_dataset
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.shift.laws import fit_polynomial_shift, fit_wlf_shift
from smpvisco.identification.shift.time_domain import shift_segments

ROOT = Path(__file__).resolve().parents[1]

LOG_TAU = np.arange(-16.0, 6.01, 0.5)
WEIGHTS = np.exp(-((LOG_TAU + 5.0) ** 2) / (2 * 4.0**2))
E_K = 1000.0 * WEIGHTS / WEIGHTS.sum()
E_INF = 1.0


def modulus(t):
    t = np.asarray(t, dtype=float)
    return E_INF + np.sum(E_K * np.exp(-t[..., None] / 10.0**LOG_TAU), axis=-1)


def make_frame(temperatures, log10a, noise=0.0, seed=0, ppd=20, t_min=10.0, t_max=1000.0):
    """Segments at the given temperatures with E_T(t) = E(t / a(T)), optional log noise.

    ``noise``: standard deviation of log10 E per point (scalar or one per segment).
    """
    rng = np.random.default_rng(seed)
    noise = np.broadcast_to(np.asarray(noise, dtype=float), (len(temperatures),))
    n = int(round(ppd * math.log10(t_max / t_min))) + 1
    t = np.geomspace(t_min, t_max, n)
    frames = []
    for k, (T, la) in enumerate(zip(temperatures, log10a, strict=True)):
        logE = np.log10(modulus(t / 10.0**la)) + noise[k] * rng.standard_normal(t.size)
        frames.append(
            pd.DataFrame(
                {
                    "segment": k + 1,
                    "temperature_C": float(T),
                    "time_s": t,
                    "modulus_MPa": 10.0**logE,
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


# A generic cubic (not any specimen's): decreasing, with an inflection near 67 degC.
POLY = (1.0e-6, -2.0e-4, -0.08, 12.0)
T_GRID = np.arange(60.0, 161.0, 10.0)  # 11 segments, 0.67..0.93 decade apart


def truth_poly(T, T_ref):
    return np.polyval(POLY, T) - np.polyval(POLY, T_ref)


def by_temperature(result):
    f = result.factors
    return f["temperature_C"].to_numpy(), f["log10_aT"].to_numpy(), f["log10_aT_std"].to_numpy()


# --------------------------------------------------------------------------- exact recovery


@pytest.mark.parametrize("refine", [False, True])
def test_exact_recovery_without_noise_polynomial_shape(refine):
    # Noiseless data: the only error is the cubic-spline interpolation of log E between
    # points 0.05 decade apart, O(h^4 f''''/384) ~ 1e-8 in log E, i.e. ~1e-7 decade of shift
    # per pair; 1e-6 allows for the accumulation over 10 pairs.
    T_ref = 110.0
    df = make_frame(T_GRID, truth_poly(T_GRID, T_ref))
    res = shift_segments(df, T_ref, refine=refine)
    T, A, std = by_temperature(res)
    np.testing.assert_allclose(A, truth_poly(T, T_ref), atol=1e-6)
    assert res.diagnostics["reference"]["on_grid"]
    assert A[T == T_ref][0] == 0.0 and std[T == T_ref][0] == 0.0
    # The cubic fit of the recovered shifts returns the generating polynomial: its values
    # agree to the shift accuracy (1e-6); coefficients to the conditioning of a cubic on
    # 60..160 degC (values 1e-6 -> c3 ~ 1e-6 / 50^3 ~ 1e-11, i.e. rtol ~ 1e-4 on c3).
    fit = res.polynomial.function
    expected = np.array(POLY) - np.array([0, 0, 0, np.polyval(POLY, T_ref)])
    np.testing.assert_allclose(fit.log10a(T), truth_poly(T, T_ref), atol=2e-6)
    np.testing.assert_allclose(fit.coefficients, expected, rtol=1e-3, atol=1e-9)
    assert res.selected == "polynomial"


def test_exact_recovery_without_noise_wlf_shape_and_wlf_fit():
    # WLF truth (C1 = 10, C2 = 110 about T_ref = 120): shifts to 1e-6 as above, and the
    # WLF fit returns C1, C2; their error is the shift error amplified by the C1-C2
    # correlation (condition number ~1e2 here), hence rtol 1e-4.
    truth = ShiftFunction.wlf(10.0, 110.0, 120.0)
    T = np.arange(80.0, 171.0, 5.0)  # 1.05 decade apart at the cold end, 0.2 at the hot
    df = make_frame(T, truth.log10a(T))
    res = shift_segments(df, 120.0, selected_fit="best")
    Tr, A, _ = by_temperature(res)
    np.testing.assert_allclose(A, truth.log10a(Tr), atol=1e-6)
    assert res.wlf.function.C1 == pytest.approx(10.0, rel=1e-4)
    assert res.wlf.function.C2 == pytest.approx(110.0, rel=1e-4)
    assert res.selected == "wlf"  # the WLF shape fits far better than a cubic
    assert res.wlf.rms_log10a < 1e-5 < res.polynomial.rms_log10a


def test_fits_recover_generating_coefficients_directly():
    # Exact values in, exact coefficients out (linear least squares: round-off only; WLF:
    # nonlinear least squares converged to 1e-15 tolerances).
    T = np.linspace(40.0, 190.0, 26)
    poly = fit_polynomial_shift(T, np.polyval(POLY, T), None, 3)
    np.testing.assert_allclose(poly.function.coefficients, POLY, rtol=1e-8)
    assert poly.rms_log10a < 1e-10
    wlf_truth = ShiftFunction.wlf(17.4, 51.6, 100.0)
    T = np.linspace(60.0, 180.0, 13)
    w = np.linspace(0.5, 2.0, T.size)  # weights do not matter for exact data
    wlf = fit_wlf_shift(T, wlf_truth.log10a(T), w, 100.0)
    assert wlf.function.C1 == pytest.approx(17.4, rel=1e-8)
    assert wlf.function.C2 == pytest.approx(51.6, rel=1e-8)


def test_wlf_fit_keeps_the_denominator_positive():
    # Data that would pull C2 below T_ref - T_min: the bound keeps C2 + T - T_ref > 0 on
    # the whole data range (so the returned function can be evaluated there).
    T = np.array([50.0, 60.0, 80.0, 100.0, 120.0])
    y = np.array([30.0, 6.0, 2.0, 0.0, -1.0])
    fit = fit_wlf_shift(T, y, None, 100.0)
    assert fit.function.C2 + T.min() - 100.0 > 0
    assert np.all(np.isfinite(fit.function.log10a(T)))


def test_small_overlap_is_enough():
    # Two segments overlapping by 0.25 decade (6 points each at 20 per decade): exact.
    df = make_frame([100.0, 110.0], [0.0, -1.75])
    res = shift_segments(df, 100.0, polynomial_order=1)
    assert res.factors["log10_aT"].iloc[1] == pytest.approx(-1.75, abs=1e-6)
    assert res.diagnostics["pairwise"][0]["overlap_decades"] == pytest.approx(0.25, abs=1e-6)


# --------------------------------------------------------------------------- reference


def test_off_grid_reference_temperature():
    # T_ref between two segments.  Cubic truth, re-referenced by the cubic through the four
    # nearest segments: exact up to the shift accuracy (1e-6) times the Lagrange weights
    # (sum of |weights| < 5 here) -> 5e-6.
    T_ref = 113.7
    df = make_frame(T_GRID, truth_poly(T_GRID, T_ref))
    res = shift_segments(df, T_ref)
    T, A, _ = by_temperature(res)
    ref = res.diagnostics["reference"]
    assert not ref["on_grid"] and ref["reference_segment_temperature_C"] == 110.0
    np.testing.assert_allclose(A, truth_poly(T, T_ref), atol=5e-6)
    # The refitted cubic then passes through 0 at T_ref to the same accuracy.
    assert abs(res.polynomial.function.log10a(T_ref)) < 5e-6
    np.testing.assert_allclose(res.factors_chain["log10_aT"], truth_poly(T, T_ref), atol=5e-6)


def test_reference_outside_the_data_is_refused():
    df = make_frame(T_GRID, truth_poly(T_GRID, 100.0))
    with pytest.raises(InputError, match="outside"):
        shift_segments(df, 200.0)


# --------------------------------------------------------------------------- noise


def test_recovery_with_noise_within_reported_uncertainty():
    # Noise 0.002 decade per point, 4x larger on the hottest (lowest-modulus) segments.
    # Independent check of the scale of the uncertainty: a neighbour shift determined from
    # n overlap points per side with |dlogE/dlogt| ~ s has std ~ sigma_pair / (s sqrt(2n)),
    # sigma_pair = sqrt(2) sigma; chained over k pairs it grows as sqrt(k).  The errors must
    # lie within 4 reported std (a 4-sigma test on 11 correlated values) and the reported
    # std must be within a factor 3 of that independent estimate.
    T_ref = 110.0
    noise = np.where(T_GRID >= 140.0, 0.008, 0.002)
    df = make_frame(T_GRID, truth_poly(T_GRID, T_ref), noise=noise, seed=3)
    res = shift_segments(df, T_ref, refine=False)
    T, A, std = by_temperature(res)
    err = A - truth_poly(T, T_ref)
    assert np.all(np.abs(err) <= 4 * std + 1e-12)

    pair_std = []
    for p in res.diagnostics["pairwise"]:
        Tc, Th = p["cold_temperature_C"], p["hot_temperature_C"]
        la = truth_poly(np.array([Tc, Th]), T_ref)
        lo, hi = max(1.0 - la[1], 1.0 - la[0]), min(3.0 - la[1], 3.0 - la[0])
        u = np.linspace(lo, hi, 50)  # reduced log time over the overlap
        slope = np.gradient(np.log10(modulus(10.0**u)), u)
        n = 0.5 * (p["n_points_cold"] + p["n_points_hot"])
        s_pair = math.hypot(noise[T_GRID == Tc][0], noise[T_GRID == Th][0])
        pair_std.append(s_pair / (np.sqrt(np.mean(slope**2)) * math.sqrt(2 * n)))
    pair_std = np.array(pair_std)
    ref = int(np.flatnonzero(T == T_ref)[0])
    independent = np.array(
        [math.sqrt(np.sum(pair_std[min(k, ref) : max(k, ref)] ** 2)) for k in range(T.size)]
    )
    mask = np.arange(T.size) != ref
    ratio = std[mask] / independent[mask]
    assert np.all((ratio > 1 / 3) & (ratio < 3)), ratio


def test_uncertainty_is_calibrated_and_global_refinement_helps():
    # Monte Carlo over 20 noise seeds with segments only 0.55 decade apart, so each overlaps
    # 3 neighbours per side and the global fit uses many non-neighbour pairs.
    # (a) z = error / reported std must have an RMS near 1.  Over blocks of 20 seeds the
    #     RMS scatters by ~0.1 (values within a seed are correlated through the chain), so
    #     the bands below are ~3-4 sigma wide: a missing factor sqrt(2) in the std fails.
    #     The neighbour shifts themselves (10 per seed, nearly independent) get a tighter band.
    # (b) the global fit must not be worse than the chain far from the reference, in
    #     reported std (more data, same model) and in actual mean squared error (15 % margin
    #     for the Monte Carlo scatter of 20 x 3 values).
    T = np.arange(120.0, 171.0, 5.0)
    T_ref = 145.0
    truth = -0.11 * (T - T_ref)
    keep, far = T != T_ref, np.abs(T - T_ref) >= 20
    stats = {name: [] for name in ("zg", "zc", "zp", "mse_g", "mse_c", "std_g", "std_c")}
    for seed in range(20):
        df = make_frame(T, truth, noise=0.003, seed=seed)
        res = shift_segments(df, T_ref, refine=True, polynomial_order=1)
        for frame, tag in ((res.factors, "g"), (res.factors_chain, "c")):
            err = frame["log10_aT"].to_numpy() - truth
            std = frame["log10_aT_std"].to_numpy()
            stats["z" + tag].extend(err[keep] / std[keep])
            stats["mse_" + tag].extend(err[far] ** 2)
            stats["std_" + tag].extend(std[far])
        stats["zp"].extend(
            (p["log10_shift"] - 0.55) / p["log10_shift_std"] for p in res.diagnostics["pairwise"]
        )

    def rms(z):
        return float(np.sqrt(np.mean(np.square(z))))

    assert 0.75 < rms(stats["zg"]) < 1.45, rms(stats["zg"])
    assert 0.75 < rms(stats["zc"]) < 1.4, rms(stats["zc"])
    assert 0.8 < rms(stats["zp"]) < 1.3, rms(stats["zp"])
    assert np.mean(stats["std_g"]) < np.mean(stats["std_c"])
    assert np.mean(stats["mse_g"]) < 1.15 * np.mean(stats["mse_c"])
    assert res.diagnostics["global"]["n_pairs"] > T.size - 1


# --------------------------------------------------------------------------- end to end


def ramp_stress(t, eps0, t_rise, log10a):
    """Exact stress of the truth for a linear strain rise (sum of exponentials)."""
    tau = 10.0**LOG_TAU * 10.0**log10a
    a = np.maximum(t - t_rise, 0.0)[:, None]
    integral = E_INF * (t[:, None] - a)[:, 0] + np.sum(
        E_K * tau * (np.exp(-a / tau) - np.exp(-t[:, None] / tau)), axis=1
    )
    return eps0 / t_rise * integral


def test_end_to_end_from_raw_files(tmp_path):
    # Raw files with the rise transient (exact ramp response), 0.2 % stress noise and
    # temperature scatter, read by ingest and shifted.  Tolerance: 4 reported std plus
    # the rise-correction bias (< 2.5e-4 relative in E, i.e. < 1.1e-4 decade, over a slope
    # >= 0.05 -> 2e-3 decade) -- see smpvisco.identification.segments.
    rng = np.random.default_rng(11)
    T = np.arange(90.0, 151.0, 10.0)
    la = truth_poly(T, 120.0)
    t = np.concatenate([np.arange(1, 50) * 0.2, np.arange(5, 601) * 2.0])
    for k, (Tk, lak) in enumerate(zip(T, la, strict=True)):
        stress = ramp_stress(t, 0.004, 1.0, lak) * (1 + 0.002 * rng.standard_normal(t.size))
        temps = Tk + 0.05 * rng.standard_normal(t.size)
        lines = [
            "# format: smpvisco-dma-segment/1",
            f"# segment: {k + 1}",
            "# rise_time [s]: 1",
            "time [s],temperature [degC],strain [%],stress [MPa]",
        ]
        strain = 0.4 * np.clip(t, 0, 1.0)
        lines += [
            f"{a:.6g},{b:.4f},{c:.6g},{d:.9g}"
            for a, b, c, d in zip(t, temps, strain, stress, strict=True)
        ]
        (tmp_path / f"seg{k:02d}.csv").write_text("\n".join(lines) + "\n")
    frame, report = load_dataset(tmp_path, "segments")
    res = shift_segments(frame, 120.0)
    Tr, A, std = by_temperature(res)
    err = A - truth_poly(Tr, 120.0)
    assert np.all(np.abs(err) <= 4 * std + 2e-3), err
    assert np.max(np.abs(err)) < 0.05
    assert res.diagnostics["reference"]["on_grid"]  # mean of readings within 0.5 degC


def test_master_curve_and_artifact_dicts():
    df = make_frame(T_GRID, truth_poly(T_GRID, 110.0))
    res = shift_segments(df, 110.0)
    mc = res.master_curve
    assert list(mc.columns) == ["segment", "temperature_C", "log10_t_reduced", "log10_E"]
    assert list(res.factors.columns) == ["segment", "temperature_C", "log10_aT", "log10_aT_std"]
    # On the master curve every point lies on the truth at its reduced time (noiseless).
    np.testing.assert_allclose(
        mc["log10_E"], np.log10(modulus(10.0 ** mc["log10_t_reduced"])), atol=1e-6
    )
    d = res.shift_fit_dict()
    assert ShiftFunction.from_dict(d["polynomial"]) == res.polynomial.function
    assert ShiftFunction.from_dict(d["wlf"]) == res.wlf.function
    assert d["selected"] == "polynomial"
    assert res.metrics()["n_segments"] == T_GRID.size


# --------------------------------------------------------------------------- bad input


def test_bad_inputs():
    df = make_frame(T_GRID[:4], truth_poly(T_GRID[:4], 60.0))
    with pytest.raises(InputError, match="missing column") as err:
        shift_segments(df.drop(columns="modulus_MPa"), 60.0)
    assert err.value.where == "column 'modulus_MPa'"
    bad = df.copy()
    bad.loc[7, "modulus_MPa"] = -1.0
    with pytest.raises(InputError, match="positive") as err:
        shift_segments(bad, 60.0)
    assert err.value.where == "row 9, column 'modulus_MPa'"
    with pytest.raises(InputError, match="at least two segments"):
        shift_segments(df[df["segment"] == 1], 60.0)
    dup = df.copy()
    dup.loc[dup["segment"] == 2, "temperature_C"] = 60.0
    with pytest.raises(InputError, match="both at 60"):
        shift_segments(dup, 60.0)
    with pytest.raises(InputError, match="unknown selection"):
        shift_segments(df, 60.0, selected_fit="vogel_fulcher")
    with pytest.raises(InputError, match="cannot determine a polynomial"):
        shift_segments(df, 60.0, polynomial_order=4)
    # Segments 6 decades apart share no times at all: shifting is impossible.
    far = make_frame([60.0, 70.0], [0.0, -6.0])
    far.loc[far["segment"] == 2, "modulus_MPa"] *= 1e-3
    with pytest.raises(InputError, match="horizontal shifting between them is impossible"):
        shift_segments(far, 60.0, polynomial_order=1)


def test_fit_functions_reject_bad_arguments():
    T = np.array([60.0, 80.0, 100.0])
    with pytest.raises(ValueError, match="at least 4 points"):
        fit_polynomial_shift(T, T * 0, None, 3)
    with pytest.raises(ValueError, match="positive"):
        fit_polynomial_shift(T, T * 0, np.array([1.0, 0.0, 1.0]), 1)
    with pytest.raises(ValueError, match="two points away from T_ref"):
        fit_wlf_shift(np.array([100.0, 110.0]), np.array([0.0, -1.0]), None, 100.0)
    with pytest.raises(ValueError, match="finite T_ref"):
        fit_wlf_shift(T, -0.1 * (T - 80), None, float("nan"))


def test_best_picks_wlf_on_the_shipped_virtual_wlf_specimen():
    """The shipped WLF specimen (data/raw/virtual_wlf, truth C1 = 14, C2 = 120 degC at
    T_ref = 117.5 degC): AICc picks WLF among the three laws and recovers C1, C2 to 0.1 %
    (measured 0.04 % and 0.02 %; the shift factors' own errors are ~0.001-0.03 decades)."""
    import yaml

    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    segments, _ = load_dataset(
        ROOT / "data/raw/virtual_wlf/relaxation",
        "segments",
        {**config["dataset"], **config["ingest"]},
    )
    result = shift_segments(segments, 117.5, selected_fit="best")
    assert result.selected == "wlf"
    candidates = result.shift_fit_dict()["selection"]["candidates"]
    assert min(candidates, key=lambda k: candidates[k]["aicc"]) == "wlf"
    assert result.wlf.function.C1 == pytest.approx(14.0, rel=1e-3)
    assert result.wlf.function.C2 == pytest.approx(120.0, rel=1e-3)
