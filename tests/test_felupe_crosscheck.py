"""Cross-check by another FE code: the exported plain card (card.json) loaded into FElupe.

A small-strain generalised Maxwell law in FElupe (``felupe.MaterialStrain``: long-term
lambda, mu; N deviatoric branches G_i, tau_i; the exponential integrator of FElupe's own
``linear_elastic_viscoelastic``, exact for a strain linear in time within a step) on one
hexahedron under uniaxial stress (symmetry faces, one face moved); FElupe assembles, applies
the boundary conditions and solves. The law is written here rather than taken from FElupe
for one reason: FElupe's computes 1 - exp(-dt/tau), which rounds to 0 when dt/tau < 1e-16,
so a glassy branch (tau a(T) up to 1e13 s against steps of 1e-6 s) loses its stiffness and
the 100 degC relaxation came out 5 % low; here -expm1(-dt/tau), the same formula exact to
round-off. Temperature enters as FElupe's time increment: the reduced time of
each step, integral of dt / a(T) with T linear in the step, a(T) from the card's own table
(read back here with scipy's CubicHermiteSpline, not the package's law). Our strip solver
(``smpvisco.mechanics.uniaxial``) runs the same protocol from the PronySeries; FElupe takes
the strip's time steps, strains and temperatures.

Tolerance and its reason. At 0.1 % strain the strip's finite-strain Cauchy stress is linear
in strain to second order (~1e-6 relative), the card's table error is < 1e-9 decades and the
quadratures agree to ~1e-10: what remains is the strip's backward-Euler time integration,
first order in the step (tests/test_uniaxial.py measures ~1.6e-2 of the peak at the default
step control). So: with step_factor 0.25 the histories agree within 3e-3 of the peak stress,
and halving the steps (0.5 -> 0.25) halves the difference (ratio 0.4-0.6): the difference is
the strip's time error, not a card or shift error (a wrong a(T) would not converge away).
"""

from __future__ import annotations

import json

import felupe as fem  # requirements-test.txt, installed by `make venv`
import numpy as np
import pytest
from felupe.math import cdya_ik, dev, dya, identity, trace
from scipy.integrate import quad
from scipy.interpolate import CubicHermiteSpline

from smpvisco.identification.card_exports.context import ExportContext
from smpvisco.identification.card_exports.plain import plain_card
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import build_protocol
from smpvisco.mechanics.uniaxial import StepControl, run_protocol

pytestmark = pytest.mark.slow  # ~15 s a case: FElupe's Newton on ~1000 steps

STRAIN = 1e-3
TOLERANCE = 3e-3  # of the peak stress at step_factor 0.25; see the module docstring
PAPER_CUBIC = ShiftFunction.polynomial([2.76e-6, -4.78e-4, -0.171, 28.2])


def card_series(shift=PAPER_CUBIC):
    """Eight branches over ten decades at T_ref = 120 degC, moduli like a glassy polymer."""
    log_tau = np.linspace(4.0, -6.0, 8)
    E = np.exp(-0.5 * ((log_tau + 1.0) / 2.5) ** 2)
    E *= 600.0 / E.sum()
    nu_g, E_eq = 0.35, 0.3
    return PronySeries(
        T_ref=120.0,
        shift=shift,
        tau=10.0**log_tau,
        E=E,
        G=E / (2 * (1 + nu_g)),
        E_eq=E_eq,
        G_eq=E_eq / 3,
        E_glassy=E_eq + E.sum(),
        E_neq=E.sum(),
        kappa=E.sum() / (3 * (1 - 2 * nu_g)),
        nu_r=0.5,
        nu_g=nu_g,
    )


def exported_card(series):
    """card.json as a reader gets it: written, serialised and parsed back."""
    return json.loads(json.dumps(plain_card(series, ExportContext(90.0, 150.0))))


def maxwell_small_strain(dε, εn, σn, ζn, λ, μ, G, τ, Δt, **kwargs):
    """FElupe's ``linear_elastic_viscoelastic`` (its documented recursion, sigma_v,i =
    a_i sigma_v,i^n + b_i dev(d eps), b_i = 2 G_i tau_i (1 - a_i) / dt) with 1 - a_i by
    expm1."""
    eye = identity(dim=3, shape=(1, 1))
    ε = εn + dε
    σ = 2 * μ * ε + λ * trace(ε) * eye
    one_minus_a = [-np.expm1(-Δt / τi) for τi in τ]
    b = [2 * Gi * τi * c / Δt for Gi, τi, c in zip(G, τ, one_minus_a, strict=True)]
    σv = ζn[0].copy()
    for i, σvni in enumerate(ζn[0]):
        σv[i] = (1.0 - one_minus_a[i]) * σvni + b[i] * dev(dε)
    dσdε = None
    if kwargs["tangent"]:
        μ_eff = μ + np.sum(b, axis=0) / 2
        λ_eff = λ - 2 / 3 * (μ_eff - μ)
        dσdε = 2 * μ_eff * cdya_ik(eye, eye) + λ_eff * dya(eye, eye)
    return dσdε, σ + np.sum(σv, axis=0), [σv]


def felupe_stress(card, times, temperatures, strains):
    """Axial stress history of FElupe's Maxwell law on one hexahedron under uniaxial stress."""
    table = card["shift"]["table"]
    log10a = CubicHermiteSpline(table["T_C"], table["log10_a"], table["dlog10a_dT_per_C"])
    G, tau = card["prony"]["G_MPa"], card["prony"]["tau_s"]
    mu, kappa = card["G_eq"], card["kappa"]
    field = fem.FieldContainer([fem.Field(fem.RegionHexahedron(fem.Cube(n=2)), dim=3)])
    umat = fem.MaterialStrain(
        material=maxwell_small_strain,
        λ=kappa - 2.0 * mu / 3.0,
        μ=mu,
        G=list(G),
        τ=list(tau),
        Δt=1.0,
        statevars=((len(G), 3, 3),),
    )
    solid = fem.SolidBody(umat, field)
    boundaries, _ = fem.dof.uniaxial(field, clamped=False, move=0.0, return_loadcase=True)
    stress = [0.0]
    for k in range(1, len(times)):
        T0, T1, dt = temperatures[k - 1], temperatures[k], times[k] - times[k - 1]
        if T0 == T1:
            reduced = dt * 10.0 ** (-float(log10a(T0)))
        else:
            reduced = (
                quad(
                    lambda s, T0=T0, T1=T1: 10.0 ** (-float(log10a(T0 + (T1 - T0) * s))),
                    0.0,
                    1.0,
                    epsrel=1e-12,
                    limit=200,
                )[0]
                * dt
            )
        umat.kwargs["Δt"] = reduced
        boundaries["move"].value = strains[k]
        dof0, dof1 = fem.dof.partition(field, boundaries)
        ext0 = fem.dof.apply(field, boundaries, dof0=dof0)
        fem.newtonraphson(items=[solid], x0=field, dof1=dof1, dof0=dof0, ext0=ext0, verbose=0)
        solid.results.update_statevars()
        stress.append(float(np.mean(solid.results.stress[0][0, 0])))
    return np.array(stress)


def strip_and_felupe(series, protocol, step_factor):
    """(strip Cauchy stress, FElupe stress) on the strip's steps."""
    mat = ViscoelasticMaterial(G_eq=series.G_eq, kappa=series.kappa, G=series.G, tau=series.tau)
    control = StepControl.from_dict({"step_factor": step_factor, "first_step_s": 1e-6})
    frame = run_protocol(mat, series.shift, protocol, control).frame
    fe = felupe_stress(
        exported_card(series),
        frame["time_s"].to_numpy(),
        frame["temperature_C"].to_numpy(),
        frame["strain"].to_numpy(),
    )
    return frame["cauchy_stress_MPa"].to_numpy(), fe


def relative_difference(ours, theirs):
    return float(np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs)))


def relaxation(T):
    """A 1 ms ramp to 0.1 % strain at T, then 1e4 s at that strain."""
    return build_protocol(
        "relax",
        {
            "initial_temperature_C": T,
            "segments": [
                {
                    "name": "rise",
                    "kind": "strain_ramp",
                    "strain_target": STRAIN,
                    "duration_s": 1e-3,
                },
                {"name": "hold", "kind": "hold", "control": "strain", "duration_s": 1e4},
            ],
        },
    )


def ramp_under_fixed_strain():
    """0.1 % strain at 100 degC, then heating to 140 degC at 2 degC/min at that strain."""
    return build_protocol(
        "ramp",
        {
            "initial_temperature_C": 100.0,
            "segments": [
                {
                    "name": "rise",
                    "kind": "strain_ramp",
                    "strain_target": STRAIN,
                    "duration_s": 1e-3,
                },
                {
                    "name": "heat",
                    "kind": "temperature_ramp",
                    "control": "strain",
                    "temperature_target_C": 140.0,
                    "rate_C_per_min": 2.0,
                },
            ],
        },
    )


def test_relaxation_at_three_temperatures_agrees_with_felupe():
    series = card_series()
    final = []
    for T in (100.0, 120.0, 140.0):
        ours, fe = strip_and_felupe(series, relaxation(T), 0.25)
        assert fe.max() > 0.5 * 3 * series.G_instantaneous * STRAIN  # the load reached it
        assert relative_difference(ours, fe) < TOLERANCE, T
        final.append(fe[-1] / fe.max())
    # the shift acts: the hotter, the more relaxed after the same 1e4 s (each by > 5 %)
    assert final[0] > 1.05 * final[1] > 1.05**2 * final[2]


def test_temperature_ramp_under_fixed_strain_agrees_with_felupe():
    series = card_series()
    differences = []
    for step_factor in (0.5, 0.25):
        ours, fe = strip_and_felupe(series, ramp_under_fixed_strain(), step_factor)
        differences.append(relative_difference(ours, fe))
    assert differences[1] < TOLERANCE
    assert 0.4 < differences[1] / differences[0] < 0.6  # first order: the strip's time error
    assert fe[-1] < 0.6 * fe.max()  # heating relaxed the stress held at fixed strain
