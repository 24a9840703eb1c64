"""Tests of smpvisco.identification.dma: eq. 11 against independent routes, sweep metrics on
known curves."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq, minimize_scalar

from smpvisco.core.errors import InputError
from smpvisco.identification import dma
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.shift.function import ShiftFunction

LINEAR_SHIFT = ShiftFunction.polynomial([-0.2, 32.0])  # log10 a = -0.2 (T - 160)


def _series(tau, E, E_eq=2.0, shift=LINEAR_SHIFT):
    tau, E = np.asarray(tau, float), np.asarray(E, float)
    return PronySeries(
        T_ref=160.0,
        shift=shift,
        tau=tau,
        E=E,
        G=E / 2.7,
        E_eq=E_eq,
        G_eq=E_eq / 3,
        E_glassy=E_eq + E.sum(),
        E_neq=E.sum(),
        kappa=E.sum() / 0.9,
        nu_r=0.5,
        nu_g=0.35,
    )


# --- eq. 11 --------------------------------------------------------------------------------


def test_single_maxwell_branch_matches_the_complex_modulus_over_40_decades():
    s = _series([1.0], [100.0])
    T = np.linspace(35.0, 285.0, 251)  # log10(w tau a) from +25.8 to -24.2
    omega = 2 * np.pi
    E1, E2, tan = dma.dynamic_moduli(s, omega, T)
    iwt = 1j * omega * s.tau[0] * s.shift.a(T)
    E_star = s.E_eq + s.E[0] * iwt / (1 + iwt)  # standard-linear-solid complex modulus
    # two exact formulas; float64 rounding only
    np.testing.assert_allclose(E1, E_star.real, rtol=1e-13)
    np.testing.assert_allclose(E2, E_star.imag, rtol=1e-12)
    np.testing.assert_allclose(tan, E_star.imag / E_star.real, rtol=1e-12)
    assert np.all(np.isfinite(E2)) and E2.min() > 0


@pytest.mark.parametrize("omega", [0.05, 1.0, 20.0])
def test_eq11_equals_the_fourier_transform_of_the_relaxation_modulus(omega):
    s = _series([30.0, 1.0, 0.02], [10.0, 50.0, 200.0], shift=ShiftFunction.wlf(17.4, 51.6, 160))

    def transient(t):
        return s.relaxation_modulus(t) - s.E_eq

    # E*(w) = i w integral_0^inf E(t) e^{-i w t} dt: E' = E_eq + w int (E - E_eq) sin,
    # E'' = w int (E - E_eq) cos; QAWF (Fourier-weighted quad) to ~1e-10
    storage = s.E_eq + omega * quad(transient, 0, np.inf, weight="sin", wvar=omega)[0]
    loss = omega * quad(transient, 0, np.inf, weight="cos", wvar=omega)[0]
    E1, E2, _ = dma.dynamic_moduli(s, omega, 160.0)  # a(T_ref) = 1 for WLF
    assert E1 == pytest.approx(storage, rel=1e-7)
    assert E2 == pytest.approx(loss, rel=1e-7)


def test_low_and_high_temperature_limits_and_broadcasting():
    s = _series([1e3, 1.0, 1e-3], [5.0, 20.0, 100.0])
    T = np.array([[20.0, 160.0, 300.0], [25.0, 150.0, 295.0]])
    E1, E2, tan = dma.dynamic_moduli(s, 2 * np.pi, T)
    assert E1.shape == E2.shape == tan.shape == (2, 3)
    # 20 degC: a = 1e28, w tau a >= 6e25: glassy, E' = E_eq + sum E_i to rounding
    assert E1[0, 0] == pytest.approx(s.E_glassy, rel=1e-14)
    # 300 degC: a = 1e-28, w tau a <= 6e-22: rubbery, E' = E_eq
    assert E1[0, 2] == pytest.approx(s.E_eq, rel=1e-14)
    assert E2[0, 0] < 1e-20 and E2[0, 2] < 1e-20
    # frequency broadcasts too
    E1w, _, _ = dma.dynamic_moduli(s, np.array([[1e-40], [1e40]]), 160.0)
    np.testing.assert_allclose(E1w.ravel(), [s.E_eq, s.E_glassy], rtol=1e-14)


def test_cell_average_turns_a_uniform_discrete_spectrum_into_the_continuous_one():
    # 61 equal terms, one per decade, tau = 1e30..1e-30: read as a box spectrum of height
    # h = E_i / ln 10 per ln tau over [10^-30.5, 10^30.5]. At w a = 1: E'' = h pi / 2 and
    # E' = E_eq + h * 30.5 ln 10 (the box integrals of x/(1+x^2) and x^2/(1+x^2)).
    E_i = 10.0
    s = _series(np.logspace(30, -30, 61), np.full(61, E_i), E_eq=1.0)
    h = E_i / np.log(10.0)
    E1, E2, _ = dma.dynamic_moduli(s, 1.0, 160.0, cell_average=True)
    # the ripple is periodic in log10 a with harmonics decaying like exp(-pi^2 m / ln 10);
    # the 16-point midpoint rule removes m = 1..15 exactly, so only rounding remains
    assert E2 == pytest.approx(h * np.pi / 2, rel=1e-10)
    assert E1 == pytest.approx(1.0 + h * 30.5 * np.log(10.0), rel=1e-10)
    raw1, raw2, _ = dma.dynamic_moduli(s, 1.0, 160.0)
    assert abs(raw2 / (h * np.pi / 2) - 1) > 1e-3  # the raw sum does ripple (~3 % here)


def test_sweep_frame_and_grid():
    s = _series([1e3, 1.0, 1e-3], [5.0, 20.0, 100.0])
    frame = dma.sweep(s, 1.0, 40.0, 172.0, 0.5)
    assert list(frame.columns) == ["temperature_C", "storage_MPa", "loss_MPa", "tan_delta"]
    assert frame["temperature_C"].iloc[0] == 40.0 and frame["temperature_C"].iloc[-1] == 172.0
    assert len(frame) == 265
    E1, E2, tan = dma.dynamic_moduli(s, 2 * np.pi, frame["temperature_C"].to_numpy())
    np.testing.assert_array_equal(frame["storage_MPa"], E1)
    np.testing.assert_array_equal(frame["tan_delta"], tan)
    with pytest.raises(ValueError, match="not a multiple"):
        dma.sweep(s, 1.0, 40.0, 172.2, 0.5)


# --- metrics on curves with known answers ------------------------------------------------------


def _frame(f, T):
    return pd.DataFrame({"temperature_C": T, "tan_delta": f(T)})


def _interp_bound(f, x, dT):
    """Linear-interpolation error of a crossing: dT^2/8 max|f''| / |f'| (2nd differences)."""
    e = 1e-3
    d1 = (f(x + e) - f(x - e)) / (2 * e)
    d2 = max(abs((f(y + e) - 2 * f(y) + f(y - e)) / e**2) for y in (x - dT, x, x + dT))
    return dT**2 / 8 * d2 / abs(d1)


def _vertex_bound(f, x, dT):
    """Parabola-vertex error through 3 samples: ~ dT^2 |f'''| / |f''| (generous constant 1)."""
    e = 1e-2
    d2 = (f(x + e) - 2 * f(x) + f(x - e)) / e**2
    d3 = (f(x + 2 * e) - 2 * f(x + e) + 2 * f(x - e) - f(x - 2 * e)) / (2 * e**3)
    return dT**2 * abs(d3) / abs(d2) + 1e-9


def test_transition_metrics_on_a_loss_peak_followed_by_a_flow_rise():
    def f(T):
        return 0.002 + 0.2 * np.exp(-((T - 100) ** 2) / (2 * 15**2)) + 0.4 * np.exp((T - 172) / 6)

    dT = 0.5
    T = np.arange(40.0, 172.0 + dT / 2, dT)
    m = dma.transition_metrics(_frame(f, T))
    assert f(172.0) > f(100.0)  # the global maximum is the flow rise at the sweep end
    peak = minimize_scalar(
        lambda x: -f(x), bounds=(80, 120), method="bounded", options={"xatol": 1e-10}
    )
    valley = minimize_scalar(f, bounds=(peak.x, 172), method="bounded", options={"xatol": 1e-10})
    assert not m["peak_at_sweep_edge"]
    assert m["tan_delta_peak_C"] == pytest.approx(peak.x, abs=_vertex_bound(f, peak.x, dT))
    assert m["tan_delta_valley_C"] == pytest.approx(valley.x, abs=_vertex_bound(f, valley.x, dT))
    baseline = f(40.0)  # f rises monotonically up to the peak
    assert m["glassy_baseline_tan_delta"] == pytest.approx(baseline, rel=1e-12)
    for key, frac in (("", 0.1), ("half_height_", 0.5)):
        level = baseline + frac * (-peak.fun - baseline)
        onset = brentq(lambda x, c=level: f(x) - c, 40, peak.x)
        end = brentq(lambda x, c=level: f(x) - c, peak.x, valley.x)  # f(valley) < level here
        # the level itself is set from the parabola-refined peak height: ~1e-9 effect
        assert m[f"{key}onset_C"] == pytest.approx(onset, abs=_interp_bound(f, onset, dT) + 1e-6)
        assert m[f"{key}end_C"] == pytest.approx(end, abs=_interp_bound(f, end, dT) + 1e-6)
        assert m[f"{key}end_rule"] == "crossing"
        assert m[f"{key}span_C"] == pytest.approx(m[f"{key}end_C"] - m[f"{key}onset_C"])


def test_transition_end_is_the_valley_when_the_next_process_overlaps():
    def f(T):
        return 0.001 + 0.2 * np.exp(-((T - 100) ** 2) / 288) + 0.3 * np.exp(-((T - 140) ** 2) / 288)

    dT = 0.5
    T = np.arange(40.0, 172.0 + dT / 2, dT)
    m = dma.transition_metrics(_frame(f, T))
    # the first distinct peak, although the second is higher
    assert m["tan_delta_peak_C"] == pytest.approx(
        minimize_scalar(lambda x: -f(x), bounds=(90, 110), method="bounded").x, abs=0.01
    )
    valley = minimize_scalar(f, bounds=(100, 140), method="bounded", options={"xatol": 1e-10})
    assert f(valley.x) > 0.001 + 0.1 * 0.2  # never back to the 10 % level before the valley
    assert m["end_rule"] == "valley"
    assert m["end_C"] == pytest.approx(valley.x, abs=_vertex_bound(f, valley.x, dT))


def test_small_ripple_does_not_make_a_peak_and_no_peak_is_flagged():
    def f(T):
        smooth = 0.002 + 0.2 * np.exp(-((T - 100) ** 2) / (2 * 15**2))
        return smooth * (1 + 0.01 * np.sin(2 * np.pi * T / 5.0))  # 1 % ripple, 5 degC period

    T = np.arange(40.0, 172.5, 0.5)
    m = dma.transition_metrics(_frame(f, T))
    assert not m["peak_at_sweep_edge"]
    # the ripple moves the maximum by at most ~ its relative amplitude / curvature scale
    assert m["tan_delta_peak_C"] == pytest.approx(100.0, abs=1.0)
    rising = dma.transition_metrics(_frame(lambda T: 0.01 + 1e-3 * T, T))
    assert rising["peak_at_sweep_edge"] and rising["tan_delta_peak_C"] == 172.0
    assert np.isnan(rising["tan_delta_valley_C"])


def test_compare_to_measured_recovers_a_known_error_profile():
    s = _series([1e3, 1.0, 1e-3], [5.0, 20.0, 100.0])
    pred = dma.sweep(s, 1.0, 40.0, 172.0, 0.5)
    T_m = np.arange(40.0, 172.0 + 1.0, 2.0)  # on the predicted grid: interpolation is exact
    E_pred = np.interp(T_m, pred["temperature_C"], pred["storage_MPa"])
    eps = 0.05 * np.sin(T_m / 10.0)
    measured = pd.DataFrame(
        {
            "temperature_C": T_m[::-1],  # order must not matter
            "storage_MPa": (E_pred * (1 + eps))[::-1],
            "tan_delta": (0.01 + np.exp(-((T_m - 107.0) ** 2) / 200.0))[::-1],
        }
    )
    out = dma.compare_to_measured(pred, measured, T_range=(60.0, 150.0))
    inside = (T_m >= 60) & (T_m <= 150)
    rel = 1 / (1 + eps[inside]) - 1
    assert out["n_points"] == inside.sum()
    assert out["storage_max_rel_error"] == pytest.approx(np.abs(rel).max(), rel=1e-10)
    assert out["storage_rms_rel_error"] == pytest.approx(np.sqrt(np.mean(rel**2)), rel=1e-10)
    assert out["measured_tan_delta_peak_C"] == pytest.approx(107.0, abs=0.05)  # vertex error
    with pytest.raises(InputError, match="missing column"):
        dma.compare_to_measured(pred, measured.drop(columns="storage_MPa"))
    with pytest.raises(InputError, match="fewer than 2"):
        dma.compare_to_measured(pred, measured, T_range=(200.0, 210.0))


# --- the whole identification chain on the virtual Nafion truth ---------------------------------


def test_chain_on_the_virtual_nafion_truth_curve():
    """Master curve at T0 from the truth (tests may read it), then eqs. 5-11 as configured.

    Reference values come from the truth itself: the rules' moduli from the curve's ends,
    the DMA peak from eq. 11 on a dense (0.05-decade, ripple-free) discretisation of the
    truth spectrum.
    """
    from pathlib import Path

    import yaml
    from scipy.special import ndtr

    from smpvisco.identification import prony as pr
    from smpvisco.identification import spectrum as sp
    from smpvisco.identification import staircase as st

    path = Path(__file__).resolve().parents[1] / "data" / "reference" / "virtual_nafion.yaml"
    if not path.exists():
        pytest.skip("virtual Nafion truth not present")
    truth = yaml.safe_load(path.read_text())
    shift = ShiftFunction.from_dict(truth["shift"])
    E_inf, E_tot = truth["E_inf_MPa"], truth["E_neq_total_MPa"]
    s = np.linspace(-45.0, 25.0, 1401)  # log10 tau
    h10 = sum(
        p["weight"]
        * E_tot
        * np.exp(-0.5 * ((s - p["center_log10_tau"]) / p["width_decades"]) ** 2)
        / (p["width_decades"] * np.sqrt(2 * np.pi))
        for p in truth["processes"]
    ) * (s[1] - s[0])
    log10_t = np.linspace(-21.0, 6.0, 541)
    log10_E = np.log10(E_inf + np.exp(-(10.0**log10_t)[:, None] / 10.0**s) @ h10)

    fit = st.prony_from_master_curve(
        log10_t,
        log10_E,
        shift,
        truth["T_ref_C"],
        n_terms=28,
        nu_rubbery=truth["nu_r"],
        nu_glassy=truth["nu_g"],
    )
    series = fit.series
    E_min, E_max = 10 ** log10_E.min(), 10 ** log10_E.max()
    assert series.G_eq == pytest.approx(E_min / 3.0, rel=1e-12)  # nu_r = 0.5
    assert series.kappa == pytest.approx((E_max - E_min) / (3 * (1 - 2 * 0.35)), rel=1e-12)
    assert series.E.sum() == pytest.approx(series.E_neq, rel=1e-12)
    assert np.all(series.E > 0)
    # one term per decade on this spectrum: 0.017 for the staircase of the *true* H, the
    # eq.-5 bias partly compensates (see report); the brief's target is 0.02
    assert pr.fit_error(series, log10_t, log10_E)["rms_log10E"] < 0.02

    # the NNLS route reproduces the true H (closed form) in the interior
    nnls, _ = sp.nnls_spectrum(log10_t, log10_E, series.E_eq, points_per_decade=4)

    def H_true(tau):
        return E_inf + sum(
            p["weight"]
            * E_tot
            * (1 - ndtr((np.log10(tau) - p["center_log10_tau"]) / p["width_decades"]))
            for p in truth["processes"]
        )

    inside = (nnls.tau > 1e-20) & (nnls.tau < 1e4)
    # E_eq = min measured (0.24) differs from E_inf (0.20) by the spectrum's tail beyond
    # t_max, which both H's count as equilibrium at long tau: compare where H >> 0.04
    d = np.abs(np.log10(nnls.H[inside]) - np.log10(H_true(nnls.tau[inside])))
    assert d.max() < 0.02

    dense = PronySeries(
        T_ref=160.0,
        shift=shift,
        tau=10.0 ** s[::-1],
        E=h10[::-1],
        G=h10[::-1] / 2.7,
        E_eq=E_inf,
        G_eq=E_inf / 3,
        E_glassy=E_inf + h10.sum(),
        E_neq=h10.sum(),
        kappa=h10.sum() / 0.9,
        nu_r=0.5,
        nu_g=0.35,
    )
    ref = dma.transition_metrics(dma.sweep(dense, 1.0, 40.0, 172.0, 0.5))
    got = dma.transition_metrics(dma.sweep(series, 1.0, 40.0, 172.0, 0.5, cell_average=True))
    # eq. 5 places the spectrum ~0.12 decade off, the staircase and the 7th-order fit add
    # their own shifts; at |dlog10 a/dT| ~ 0.13/degC near 107 degC, 0.4 decade is 3 degC
    assert got["tan_delta_peak_C"] == pytest.approx(ref["tan_delta_peak_C"], abs=3.0)
    assert got["tan_delta_valley_C"] == pytest.approx(ref["tan_delta_valley_C"], abs=4.0)
    assert got["onset_C"] == pytest.approx(ref["onset_C"], abs=4.0)
