"""Tests of the uniaxial strip driver against analytic and independent linear solutions."""

import numpy as np
import pytest
from scipy.integrate import quad

from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import build_protocol
from smpvisco.mechanics.uniaxial import (
    StepControl,
    branch_stress_distribution,
    reduced_time_increment,
    run_protocol,
)

EQ10 = ShiftFunction.polynomial((2.76e-6, -4.78e-4, -0.171, 28.2))  # test input only
UNIT_SHIFT = ShiftFunction.polynomial((0.0,))  # a(T) = 1


def incompressible(G_eq, G, tau):
    """kappa = 1e4 x the glassy shear modulus: E_i = 3 G_i to ~1e-4."""
    G = np.asarray(G, float)
    return ViscoelasticMaterial(G_eq=G_eq, kappa=1e4 * (G_eq + G.sum()), G=G, tau=np.asarray(tau))


def small_virtual_series(n=10):
    """A coarse stand-in for a broad Nafion-like spectrum (1e6 .. 1e-21 s)."""
    log_tau = np.linspace(6.0, -21.0, n)
    E = np.exp(-0.5 * ((log_tau + 12.0) / 3.5) ** 2) + 0.2 * np.exp(
        -0.5 * ((log_tau + 2) / 2.5) ** 2
    )
    E *= 600.0 / E.sum()
    return incompressible(0.07, E / 3.0, 10.0**log_tau)


def test_reduced_time_increment_is_exact_for_a_fast_cooling_step():
    # 150 -> 40 degC in 10 s: a(T) changes by ~20 decades within the step
    exact, _ = quad(
        lambda t: 10.0 ** (-EQ10.log10a(150.0 - 11.0 * t)), 0.0, 10.0, limit=500, epsrel=1e-13
    )
    assert reduced_time_increment(EQ10, 150.0, 40.0, 10.0) == pytest.approx(exact, rel=1e-9)
    assert reduced_time_increment(EQ10, 100.0, 100.0, 3.0) == pytest.approx(
        3.0 / EQ10.a(100.0), rel=1e-14
    )
    wlf = ShiftFunction.wlf(17.4, 51.6, 100.0)
    exact, _ = quad(lambda t: 10.0 ** (-wlf.log10a(80.0 + t)), 0.0, 60.0, epsrel=1e-13)
    assert reduced_time_increment(wlf, 80.0, 140.0, 60.0) == pytest.approx(exact, rel=1e-9)
    assert reduced_time_increment(EQ10, 80.0, 90.0, 0.0) == 0.0


def _relaxation_protocol(eps0, rise_s, hold_s, T=100.0):
    return build_protocol(
        "relax",
        {
            "initial_temperature_C": T,
            "segments": [
                {
                    "name": "rise",
                    "kind": "strain_ramp",
                    "strain_target": eps0,
                    "duration_s": rise_s,
                },
                {"name": "hold", "kind": "hold", "control": "strain", "duration_s": hold_s},
            ],
        },
    )


def _linear_ramp_hold_stress(t, eps0, rise, E_eq, E, tau):
    """Exact linear stress of a ramp to eps0 in ``rise`` then hold (Boltzmann superposition)."""
    t = np.asarray(t)[:, None]
    r = eps0 / rise
    up = r * (E_eq * t[:, 0] + (E * tau * (1 - np.exp(-t / tau))).sum(axis=1))
    after = r * (E_eq * rise + (E * tau * np.exp(-t / tau) * (np.exp(rise / tau) - 1)).sum(axis=1))
    return np.where(t[:, 0] <= rise, up, after)


def test_prony_relaxation_at_small_strain_converges_to_the_linear_solution():
    """E(t) = 3 G_eq + sum 3 G_i exp(-t/tau_i) after a 1 ms ramp to 0.1 % strain.

    Cauchy stress of the neo-Hookean strip is linear in strain to second order, so the
    nonlinear error is ~1e-6; the remaining error is backward Euler's, first order in dt:
    it must halve with step_factor.
    """
    G_eq, G, tau = 0.5, np.array([30.0, 10.0, 3.0, 1.0]), np.array([1e3, 10.0, 0.1, 1e-3])
    mat = incompressible(G_eq, G, tau)
    eps0, rise = 1e-3, 1e-3
    protocol = _relaxation_protocol(eps0, rise, 2e3)
    errors = []
    for f in (1.0, 0.5):
        res = run_protocol(mat, UNIT_SHIFT, protocol, StepControl(step_factor=f, first_step_s=1e-5))
        fr = res.frame.iloc[1:]
        exact = _linear_ramp_hold_stress(fr["time_s"].to_numpy(), eps0, rise, 3 * G_eq, 3 * G, tau)
        errors.append(np.max(np.abs(fr["cauchy_stress_MPa"].to_numpy() - exact)) / exact.max())
        # incompressible lateral contraction mu = lambda^(-1/2), to G / kappa = 1e-4
        lam = 1 + fr["strain"].to_numpy()
        np.testing.assert_allclose(fr["lateral_stretch"], lam**-0.5, rtol=2e-4 * eps0 + 1e-12)
    assert errors[0] < 2e-2  # measured ~1.6e-2 with the default bounds
    assert 0.4 < errors[1] / errors[0] < 0.6


def test_time_temperature_superposition_of_a_relaxation():
    """At temperature T every time scale is tau a(T): a protocol with all durations times a(T)
    gives the same stresses as the one at a = 1 (step sizes scale with the durations too)."""
    mat = incompressible(0.2, [5.0, 2.0, 1.0], [10.0, 0.1, 1e-3])
    T = 120.0
    aT = float(EQ10.a(T))
    base = run_protocol(mat, UNIT_SHIFT, _relaxation_protocol(0.2, 0.01, 50.0, T))
    scaled_control = StepControl(first_step_s=0.05 * aT, max_time_step_s=60.0 * aT)
    shifted = run_protocol(
        mat, EQ10, _relaxation_protocol(0.2, 0.01 * aT, 50.0 * aT, T), scaled_control
    )
    assert len(base.frame) == len(shifted.frame)
    np.testing.assert_allclose(shifted.frame["time_s"] / aT, base.frame["time_s"], rtol=1e-10)
    # only round-off differs (reduced time dt / a(T) vs dt)
    np.testing.assert_allclose(
        shifted.frame["stress_MPa"], base.frame["stress_MPa"], rtol=1e-8, atol=1e-12
    )


@pytest.mark.parametrize("log10a, which", [(30.0, "frozen"), (-40.0, "relaxed")])
def test_large_strain_elastic_limits_through_the_driver(log10a, which):
    """a(T) = 1e30: nothing relaxes, G = G_eq + sum G_i; a = 1e-40: G = G_eq. Cauchy stress
    of the incompressible neo-Hookean strip sigma = G (lambda^2 - 1/lambda); compressibility
    error O(G/kappa) = 1e-4."""
    G_eq, G = 0.3, np.array([2.0, 1.0])
    mat = incompressible(G_eq, G, [1.0, 1e-2])
    protocol = build_protocol(
        "pull",
        {
            "initial_temperature_C": 100.0,
            "segments": [{"kind": "strain_ramp", "strain_target": 1.0, "duration_s": 100.0}],
        },
    )
    res = run_protocol(mat, ShiftFunction.polynomial((log10a,)), protocol)
    fr = res.frame.iloc[1:]
    lam = 1 + fr["strain"].to_numpy()
    modulus = G_eq + G.sum() if which == "frozen" else G_eq
    np.testing.assert_allclose(fr["cauchy_stress_MPa"], modulus * (lam**2 - 1 / lam), rtol=3e-4)
    # nominal = Cauchy * J / lambda = Cauchy / lambda at J = 1
    np.testing.assert_allclose(fr["stress_MPa"], fr["cauchy_stress_MPa"] / lam, rtol=3e-4)


def _shape_memory_spec(eps_max, T_prog):
    return {
        "initial_temperature_C": T_prog,
        "segments": [
            {"name": "stretch", "kind": "strain_ramp", "strain_target": eps_max,
             "duration_s": 120.0},
            {"name": "cool", "kind": "temperature_ramp", "control": "strain",
             "temperature_target_C": 40.0, "rate_C_per_min": 3.0},
            {"name": "fix", "kind": "hold", "control": "strain", "duration_s": 300.0},
            {"name": "unload", "kind": "release", "duration_s": 60.0},
            {"name": "recover", "kind": "temperature_ramp", "control": "force",
             "temperature_target_C": 160.0, "rate_C_per_min": 1.0},
        ],
    }  # fmt: skip


def linear_1d_strain_history(mat, shift, spec, dt=1.0):
    """Independent route: 1-D linear Maxwell model E_i = 3 G_i (incompressible), with exact
    exponential integration in reduced time on a uniform 1 s grid, Simpson's rule for the
    reduced time, and force control solved in closed form per step."""
    E_eq, E, tau = 3 * mat.G_eq, 3 * np.asarray(mat.G), np.asarray(mat.tau)
    T, eps, sigma = spec["initial_temperature_C"], 0.0, np.zeros(E.size)
    times, strains = [0.0], [0.0]
    t = 0.0
    for seg in spec["segments"]:
        if seg["kind"] == "temperature_ramp":
            T_end = seg["temperature_target_C"]
            duration = abs(T_end - T) / seg["rate_C_per_min"] * 60
        else:
            T_end, duration = T, seg["duration_s"]
        n = max(1, int(round(duration / dt)))
        h = duration / n
        eps0, force0 = eps, E_eq * eps + sigma.sum()
        for j in range(1, n + 1):
            Ta, Tb = T + (T_end - T) * (j - 1) / n, T + (T_end - T) * j / n
            a = [10.0 ** -shift.log10a(x) for x in (Ta, 0.5 * (Ta + Tb), Tb)]
            dxi = h * (a[0] + 4 * a[1] + a[2]) / 6
            decay = np.exp(-dxi / tau)
            gain = np.where(dxi / tau > 1e-12, tau / dxi * (1 - decay), 1.0)
            if (
                seg.get("control", "strain" if seg["kind"] == "strain_ramp" else "force")
                == "strain"
            ):
                target = seg.get("strain_target", eps0) if seg["kind"] == "strain_ramp" else eps0
                eps_new = eps0 + (target - eps0) * j / n
            else:
                force = force0 * (1 - j / n) if seg["kind"] == "release" else 0.0
                # force = E_eq eps_new + sum(sigma decay + E gain (eps_new - eps))
                eps_new = (force - np.sum(sigma * decay) + np.sum(E * gain) * eps) / (
                    E_eq + np.sum(E * gain)
                )
            sigma = sigma * decay + E * gain * (eps_new - eps)
            eps = eps_new
            t += h
            times.append(t)
            strains.append(eps)
        T = T_end
    return np.array(times), np.array(strains)


@pytest.mark.parametrize("T_prog", [120.0, 85.0])
def test_small_strain_shape_memory_cycle_converges_to_linear_theory(T_prog):
    """Program 0.1 % at T_prog, fix at 40 degC, free recovery: the finite-strain driver must
    converge to the independent linear 1-D solution. Nonlinearity is O(eps) = 1e-3 of the
    strain and the reference's own 1 s discretisation error ~1e-6 of it (checked at 0.5 s),
    so the difference is the driver's first-order time-step error: it must halve with
    step_factor and be below 1 % of the programmed strain at step_factor 0.5 (this coarse
    10-term spectrum releases its stress in large lumps, the hardest case for the steps)."""
    mat = small_virtual_series()
    eps_max = 1e-3
    spec = _shape_memory_spec(eps_max, T_prog)
    t_ref, eps_ref = linear_1d_strain_history(mat, EQ10, spec)
    errors = []
    for f in (1.0, 0.5):
        fr = run_protocol(mat, EQ10, build_protocol("sme", spec), StepControl(step_factor=f)).frame
        diff = np.abs(fr["strain"].to_numpy() - np.interp(fr["time_s"], t_ref, eps_ref))
        errors.append(np.max(diff) / eps_max)
    assert errors[1] < 1e-2
    assert 0.4 < errors[1] / errors[0] < 0.6
    # the cycle really recovers: fixed strain well above zero, final strain ~0
    rec = fr[fr["segment"] == "recover"]
    assert rec["strain"].iloc[0] > 0.3 * eps_max
    assert abs(rec["strain"].iloc[-1]) < 0.05 * eps_max


def test_time_step_convergence_is_first_order():
    """Halving all steps must roughly halve the change of the strain history (backward Euler
    is first order; at step_factor 2 the steps are not yet asymptotic, measured ratio 0.6).
    The finer run is interpolated onto the coarser run's times, so the interpolation error
    is the finer run's, a quarter of the coarser's."""
    mat = small_virtual_series()
    protocol = build_protocol("sme", _shape_memory_spec(0.5, 120.0))
    runs = [run_protocol(mat, EQ10, protocol, StepControl(step_factor=f)) for f in (2, 1, 0.5)]

    def change(coarse, fine):
        fc, ff = coarse.frame, fine.frame
        return np.max(np.abs(fc["strain"] - np.interp(fc["time_s"], ff["time_s"], ff["strain"])))

    d1, d2 = change(runs[0], runs[1]), change(runs[1], runs[2])
    assert d2 < 2e-3  # of a 50 % programmed strain (measured 1.1e-3)
    assert 0.3 < d2 / d1 < 0.75


def test_frame_follows_the_protocol_and_snapshots_add_up():
    mat = small_virtual_series()
    protocol = build_protocol("sme", _shape_memory_spec(0.5, 120.0))
    res = run_protocol(mat, EQ10, protocol)
    fr = res.frame
    assert list(fr.columns[:6]) == [
        "time_s", "temperature_C", "strain", "stress_MPa", "cauchy_stress_MPa", "lateral_stretch"
    ]  # fmt: skip
    assert np.all(np.diff(fr["time_s"]) > 0)
    ends = fr.groupby("segment", sort=False).last()
    assert ends.loc["stretch", "strain"] == pytest.approx(0.5, abs=1e-14)
    # cooling 120 -> 40 at 3 degC/min takes 1600 s
    t_cool = ends.loc["cool", "time_s"] - ends.loc["stretch", "time_s"]
    assert t_cool == pytest.approx(1600.0, rel=1e-12)
    assert ends.loc["recover", "temperature_C"] == pytest.approx(160.0)
    # zero force to the Newton tolerance: residual ~ stiffness (~kappa) x 1e-13 stretch
    force_rows = fr[fr["segment"] == "recover"]
    assert np.max(np.abs(force_rows["stress_MPa"])) < 1e-12 * mat.kappa
    assert abs(ends.loc["unload", "stress_MPa"]) < 1e-12 * mat.kappa
    # Fig. 4b snapshot: branch contributions + equilibrium part = total axial Cauchy stress
    snap = res.snapshots["cool"]
    lam, mu = 1 + ends.loc["cool", "strain"], ends.loc["cool", "lateral_stretch"]
    J = lam * mu * mu
    eq = mat.G_eq * (lam**2 - mu**2) * J ** (-2 / 3) / J
    assert snap["branch_axial_stress_MPa"].sum() + eq == pytest.approx(
        snap["cauchy_stress_MPa"], rel=1e-9
    )
    dist = branch_stress_distribution(snap)
    assert dist["normalised"].sum() == pytest.approx(1.0)
    np.testing.assert_array_equal(dist["tau_s"], mat.tau)


def test_zero_length_release_is_an_elastic_jump():
    mat = incompressible(0.1, [10.0], [1e9])
    protocol = build_protocol(
        "jump",
        {
            "initial_temperature_C": 100.0,
            "segments": [
                {"kind": "strain_ramp", "strain_target": 0.2, "duration_s": 1.0},
                {"name": "unload", "kind": "release", "duration_s": 0.0},
            ],
        },
    )
    res = run_protocol(mat, UNIT_SHIFT, protocol)
    end = res.frame.iloc[-1]
    assert abs(end["stress_MPa"]) < 1e-12 * mat.kappa  # Newton tolerance, see above
    # tau = 1e9 s: the 1 s ramp leaves the branch elastic (viscous strain ~ 0.2 * 1e-9), so
    # the instantaneous unloading takes the strip back to its original length
    assert abs(end["strain"]) < 1e-8
    assert len(res.frame[res.frame["segment"] == "unload"]) == 1
