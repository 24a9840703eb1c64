"""Synthetic "virtual specimen" generator: the truth behind the shipped raw DMA data.

This module is deliberately kept apart from the analysis: it reads a truth file
(``data/reference/<specimen>.yaml``) and writes instrument-like raw CSVs
(``data/raw/<specimen>/``).  No analysis module may import it; tests and the report's
"recovered vs truth" tables do.

Truth (units MPa, s, degC; described in ``docs/virtual-specimens.md``)
-----------------------------------------------------------------------
Relaxation modulus at the reference temperature, a continuous spectrum (paper eq. 3-4)::

    E(t) = E_inf + integral h10(s) exp(-t / 10^s) ds,        s = log10 tau
    h10(s) = E_neq_total * sum_k w_k N(s; c_k, sigma_k)      (per decade of tau)

so h(tau) per unit ln tau (paper eq. 4, 5) is h10 / ln 10 and the cumulative spectrum
including E_inf (paper eq. 6, 7, 9) is ``H(tau) = E_inf + E_neq_total sum_k w_k
Phi((c_k - log10 tau) / sigma_k)``.  At temperature T every relaxation time becomes
``tau a(T)`` with ``log10 a(T)`` from the truth's ``ShiftFunction`` used exactly as written
(for the paper's eq. 10 cubic that is -0.09 at T_ref = 160 degC, not 0).  ``T=None`` in
the functions below means the unshifted spectrum, i.e. the master curve at T_ref.

Virtual stress-relaxation segment (paper Sec. 2.1.1): strain rises linearly from 0 to
eps0 over t_r, then is held.  The stress is the exact Boltzmann convolution::

    sigma(t) = (eps0 / t_r) integral_{a}^{t} E_T(v) dv,   a = max(0, t - t_r),  D = t - a

which per exponential has the closed form ``tau' e^{-a/tau'} (1 - e^{-D/tau'})
= D e^{-a/tau'} phi(D/tau')`` with ``phi(r) = (1 - e^{-r}) / r`` (evaluated without
cancellation), so ``sigma = eps0 (D/t_r) [E_inf + integral h10 e^{-a/tau'} phi(D/tau') ds]``.

Virtual temperature sweep (paper Sec. 2.1.2, eq. 11 with a continuous spectrum)::

    E'  = E_inf + integral h10(s) x^2 / (1 + x^2) ds,   E'' = integral h10(s) x / (1 + x^2) ds,
    x = omega 10^s a(T)

evaluated quasi-statically at each sample temperature of the heating ramp.

Quadrature over s: the trapezoidal rule on a uniform grid from min(c_k - 10 sigma_k) to
max(c_k + 10 sigma_k) (Gaussian tails beyond 10 sigma carry < 1e-22 of the mass).  The
integrands are analytic in s and decay at both ends, where the trapezoidal rule converges
geometrically: the nearest complex singularity (the poles of the Debye kernels at
Im s = +-pi / (2 ln 10) = 0.68 decade) bounds the error by ~exp(-2 pi 0.68 / ds), i.e.
~1e-37 for ds = 0.05 decade; the test suite checks the grid against one twice as fine.
Every kernel lies in [0, 1], so the tail cut adds an absolute error below
2 Phi(-10) E_neq_total ~ 1e-20 MPa (relative accuracy is lost only for values that small,
e.g. E'' deep in the glass).

Noise (seeded; all draws from ``numpy.random.default_rng(seed)`` in this fixed order):
for each segment in protocol order, ``standard_normal(n)`` three times, for the
temperature read-out, the multiplicative stress noise and the force noise; then for the
sweep, ``standard_normal(m)`` three times for temperature, E' and E''.  Measured stress
``sigma (1 + s_rel z1) + (F_sd / A) z2``, measured temperature ``T_set + T_sd z0``.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.optimize import brentq
from scipy.special import ndtr

from smpvisco.core.errors import InputError
from smpvisco.core.io import atomic_write_text
from smpvisco.core.schema import load_yaml
from smpvisco.identification.shift.function import ShiftFunction

LN10 = math.log(10.0)

# Trapezoidal step in log10(tau) and the Gaussian tail cut (see module docstring).
QUAD_STEP_DECADES = 0.05
QUAD_TAIL_SIGMAS = 10.0
# Largest exponent handed to exp(); exp(-e^700) is 0 in double precision anyway.
_MAX_EXPONENT = 700.0
# Points per vectorised block: bounds the (points x quadrature nodes) work array.
_BLOCK = 4096

SEGMENT_FORMAT = "smpvisco-dma-segment/1"
SWEEP_FORMAT = "smpvisco-dma-sweep/1"

# Conversions from the package's internal units to the units a CSV may be written in.
_TIME_FROM_S = {"s": 1.0, "min": 1.0 / 60.0}
_STRESS_FROM_MPA = {"Pa": 1e6, "kPa": 1e3, "MPa": 1.0, "GPa": 1e-3}
_STRAIN_FROM_FRACTION = {"%": 100.0, "-": 1.0}
_TEMPERATURE_OFFSET_FROM_C = {"degC": 0.0, "K": 273.15}


@dataclass(frozen=True)
class LogNormalProcess:
    """One relaxation process: weight * E_neq_total * N(log10 tau; center, width)."""

    name: str
    center_log10_tau: float
    width_decades: float
    weight: float


@dataclass(frozen=True)
class RelaxationProtocol:
    temperatures: tuple[float, ...]  # set points in test order, degC
    strain_step: float  # fraction
    rise_time: float  # s
    record_length: float  # s, time of the last sample (origin: start of the rise)
    sampling: tuple[tuple[float, float], ...]  # (interval s, until s), consecutive stages
    cross_section: float  # mm^2
    units: dict  # column units: time, temperature, strain, stress


@dataclass(frozen=True)
class SweepProtocol:
    T_start: float  # degC
    T_end: float  # degC
    heating_rate: float  # degC/min
    frequency: float  # Hz
    strain_amplitude: float  # fraction
    sample_interval: float  # s


@dataclass(frozen=True)
class NoiseModel:
    force_sd: float  # N
    stress_relative_sd: float  # fraction of the stress
    temperature_sd: float  # degC, relaxation segments
    sweep_modulus_relative_sd: float  # fraction, on E' and E'' independently
    sweep_temperature_sd: float  # degC


@dataclass(frozen=True)
class VirtualSpecimen:
    name: str
    shift: ShiftFunction
    T_ref: float
    E_inf: float
    E_neq_total: float
    processes: tuple[LogNormalProcess, ...]
    nu_r: float
    nu_g: float
    protocol: RelaxationProtocol
    sweep: SweepProtocol
    noise: NoiseModel
    seed: int

    @property
    def E_glassy(self) -> float:
        return self.E_inf + self.E_neq_total

    @property
    def kappa(self) -> float:
        return self.E_neq_total / (3.0 * (1.0 - 2.0 * self.nu_g))


# --------------------------------------------------------------------------- loading


def _instrument(raw: dict, path) -> tuple[RelaxationProtocol, SweepProtocol, NoiseModel]:
    """The virtual instrument of a schema-valid truth file: protocols and noise."""
    rel, sw, nz = raw["protocol"]["relaxation"], raw["protocol"]["temperature_sweep"], raw["noise"]
    protocol = RelaxationProtocol(
        temperatures=tuple(float(T) for T in rel["temperatures"]),
        strain_step=rel["strain_step_percent"] / 100.0,
        rise_time=float(rel["rise_time_s"]),
        record_length=float(rel["record_length_s"]),
        sampling=tuple((float(s["interval_s"]), float(s["until_s"])) for s in rel["sampling"]),
        cross_section=float(rel["width_mm"] * rel["thickness_mm"]),
        units={k: str(rel["units"][k]) for k in ("time", "temperature", "strain", "stress")},
    )
    if abs(protocol.sampling[-1][1] - protocol.record_length) > 1e-9:
        raise InputError(
            path, "last sampling stage must end at record_length_s", "protocol.relaxation.sampling"
        )
    sweep = SweepProtocol(
        T_start=float(sw["T_start_C"]),
        T_end=float(sw["T_end_C"]),
        heating_rate=float(sw["heating_rate_C_per_min"]),
        frequency=float(sw["frequency_Hz"]),
        strain_amplitude=sw["strain_amplitude_percent"] / 100.0,
        sample_interval=float(sw["sample_interval_s"]),
    )
    noise = NoiseModel(
        force_sd=float(nz["force_sd_N"]),
        stress_relative_sd=float(nz["stress_relative_sd"]),
        temperature_sd=float(nz["temperature_sd_C"]),
        sweep_modulus_relative_sd=float(nz["sweep_modulus_relative_sd"]),
        sweep_temperature_sd=float(nz["sweep_temperature_sd_C"]),
    )
    return protocol, sweep, noise


def load_truth(path) -> VirtualSpecimen:
    """Read a truth YAML (see ``data/reference/virtual_nafion.yaml``) and validate it.

    Keys, types and ranges are checked against ``smpvisco/core/schemas/truth.schema.yaml``;
    here only what a schema cannot say: weights that add up to 1, a sampling that ends at
    the record length, a shift function finite at every temperature the instrument visits.

    Parameters
    ----------
    path : str or Path
        The truth file.

    Returns
    -------
    VirtualSpecimen
        The specimen; an ``InputError`` names the file and key path of a bad entry.
    """
    path = Path(path)
    raw = load_yaml(path, "truth")
    try:
        shift = ShiftFunction.from_dict(raw["shift"])
    except ValueError as exc:
        raise InputError(path, f"bad shift function: {exc}", where="shift") from None
    processes = tuple(
        LogNormalProcess(
            name=str(p.get("name", f"process_{i}")),
            center_log10_tau=float(p["center_log10_tau"]),
            width_decades=float(p["width_decades"]),
            weight=float(p["weight"]),
        )
        for i, p in enumerate(raw["processes"])
    )
    total_weight = sum(p.weight for p in processes)
    # Weights are fractions of E_neq_total written with a few digits: demand they add up.
    if abs(total_weight - 1.0) > 1e-9:
        raise InputError(path, f"process weights sum to {total_weight!r}, not 1", "processes")

    protocol, sweep, noise = _instrument(raw, path)
    spec = VirtualSpecimen(
        name=str(raw["specimen"]),
        shift=shift,
        T_ref=float(raw["T_ref_C"]),
        E_inf=float(raw["E_inf_MPa"]),
        E_neq_total=float(raw["E_neq_total_MPa"]),
        processes=processes,
        nu_r=float(raw["nu_r"]),
        nu_g=float(raw["nu_g"]),
        protocol=protocol,
        sweep=sweep,
        noise=noise,
        seed=int(raw["seed"]),
    )
    # A WLF shift is singular below T_ref - C2: every temperature the virtual instrument
    # visits must lie above it (ShiftFunction raises there).
    visited = [*protocol.temperatures, sweep.T_start, sweep.T_end]
    try:
        log10a = shift.log10a(np.array(visited))
    except ValueError as exc:
        raise InputError(path, f"protocol temperatures: {exc}", where="protocol") from None
    if not np.all(np.isfinite(log10a)):
        raise InputError(path, "shift factor not finite at a protocol temperature", "protocol")
    return spec


# --------------------------------------------------------------------------- ensemble


def _scaled_shift(shift: ShiftFunction, factor: float, T_ref: float) -> ShiftFunction:
    """log10 a -> factor (log10 a - log10 a(T_ref)) + log10 a(T_ref) (exactly, for every
    kind: the cubic's constant keeps a(T_ref); WLF's C1 and Arrhenius' Ea scale about the
    law's own reference, where log10 a = 0, which is the same relative to T_ref)."""
    if shift.kind == "polynomial":
        c = factor * np.asarray(shift.coefficients, dtype=float)
        c[-1] += (1.0 - factor) * float(shift.log10a(T_ref))
        return ShiftFunction.polynomial(c)
    if shift.kind == "wlf":
        return ShiftFunction.wlf(factor * shift.C1, shift.C2, shift.T_ref)
    return ShiftFunction.arrhenius(factor * shift.Ea, shift.T_ref)


def _visited_temperatures(spec: VirtualSpecimen) -> np.ndarray:
    """Every temperature the virtual instrument visits, 1 degC apart or finer."""
    T = [*spec.protocol.temperatures, spec.sweep.T_start, spec.sweep.T_end]
    lo, hi = min(T), max(T)
    return np.linspace(lo, hi, max(int(hi - lo), 1) + 1)


def perturbed_truth(
    spec: VirtualSpecimen, perturbation: dict, index: int, *, max_draws: int = 100
) -> VirtualSpecimen:
    """A truth drawn around ``spec``: one member of an ensemble of virtual specimens.

    The coverage study's ensemble mode (``uncertainty.coverage.truths: ensemble``) judges
    its bands over materials rather than over noise on one material. Draws come from
    ``numpy.random.default_rng([perturbation["seed"], index])``, in this order per
    attempt: one standard normal per process for the centres, one per process for the
    widths, one per process for the weights, one for E_inf and one for the shift:

    * centre_k + centre_sd_decades z (decades of tau);
    * width_k exp(width_log_sd z);
    * weight_k exp(weight_log_sd z), renormalised to add up to 1 (a single process keeps
      weight 1);
    * E_inf exp(E_inf_log_sd z) (E_neq_total, hence E_glassy - E_inf and kappa, kept);
    * log10 a(T) - log10 a(T_ref) scaled by 1 + shift_relative_sd z.

    Widths, weights and E_inf stay positive by construction (so the spectrum's mass does).
    A draw is rejected, and the next one from the same generator taken (so the result
    depends on the seed and index only), when its shift is not strictly decreasing over
    the temperatures the instrument visits (a factor 1 + s z <= 0, or a WLF singularity),
    or when its temperature sweep shows no distinct tan d peak of the glass transition
    (``peak_at_sweep_edge`` of ``smpvisco.identification.dma.transition_metrics``): a
    specimen whose transition merges into the flow's rise is not the material whose
    transition the study identifies (about one draw in five of the default spreads on the
    virtual Nafion, mostly with a wide alpha process).

    Parameters
    ----------
    spec : VirtualSpecimen
        The shipped truth (:func:`load_truth`).
    perturbation : dict
        ``seed``, ``centre_sd_decades``, ``width_log_sd``, ``weight_log_sd``,
        ``E_inf_log_sd``, ``shift_relative_sd`` (``uncertainty.coverage.truth_perturbation``).
    index : int
        Member of the ensemble (the coverage realisation).
    max_draws : int
        Attempts before giving up (a spread so large that the shift's slope changes sign).

    Returns
    -------
    VirtualSpecimen
        The drawn truth; protocol, noise, seed and Poisson's ratios those of ``spec``.
    """
    rng = np.random.default_rng([int(perturbation["seed"]), int(index)])
    visited = _visited_temperatures(spec)
    for _ in range(int(max_draws)):
        drawn = _draw_truth(spec, perturbation, rng)
        if drawn is None or not _decreasing(drawn.shift, visited):
            continue
        if _distinct_transition(drawn):
            return drawn
    raise ValueError(
        f"perturbed_truth: no draw in {max_draws} with a shift decreasing over "
        f"{visited[0]:g}-{visited[-1]:g} degC and a distinct tan d peak in the sweep"
    )


def _distinct_transition(spec: VirtualSpecimen) -> bool:
    """Does the truth's temperature sweep show its glass transition as a distinct tan d peak
    (``smpvisco.identification.dma.transition_metrics``), not only the flow's rise?"""
    import pandas as pd

    from smpvisco.identification.dma import transition_metrics

    T = sweep_temperatures(spec.sweep)
    storage, loss = dynamic_moduli(spec, 2.0 * math.pi * spec.sweep.frequency, T)
    frame = pd.DataFrame({"temperature_C": T, "tan_delta": np.asarray(loss) / storage})
    return not transition_metrics(frame)["peak_at_sweep_edge"]


def _draw_truth(spec: VirtualSpecimen, p: dict, rng) -> VirtualSpecimen | None:
    """One attempt of :func:`perturbed_truth` (None: the shift's scale factor is <= 0)."""
    c, w, m = _centres_widths_weights(spec)
    centres = c + float(p["centre_sd_decades"]) * rng.standard_normal(c.size)
    widths = w * np.exp(float(p["width_log_sd"]) * rng.standard_normal(w.size))
    weights = m * np.exp(float(p["weight_log_sd"]) * rng.standard_normal(m.size))
    E_inf = spec.E_inf * math.exp(float(p["E_inf_log_sd"]) * rng.standard_normal())
    factor = 1.0 + float(p["shift_relative_sd"]) * rng.standard_normal()
    if factor <= 0:
        return None
    weights = weights / weights.sum()
    processes = tuple(
        replace(proc, center_log10_tau=float(ci), width_decades=float(wi), weight=float(mi))
        for proc, ci, wi, mi in zip(spec.processes, centres, widths, weights, strict=True)
    )
    shift = _scaled_shift(spec.shift, factor, spec.T_ref)
    return replace(spec, shift=shift, E_inf=float(E_inf), processes=processes)


def _decreasing(shift: ShiftFunction, temperatures) -> bool:
    """Is log10 a finite and strictly decreasing at every one of ``temperatures``?"""
    try:
        slope = np.asarray(shift.dlog10a_dT(temperatures), dtype=float)
        values = np.asarray(shift.log10a(temperatures), dtype=float)  # WLF: raises below
    except ValueError:  # its singularity
        return False
    return bool(np.all(slope < 0) and np.all(np.isfinite(values)))


def truth_parameters(spec: VirtualSpecimen) -> dict:
    """The drawn parameters of a truth, JSON-ready (what :func:`perturbed_truth` changes).

    Parameters
    ----------
    spec : VirtualSpecimen

    Returns
    -------
    dict
        ``E_inf_MPa``, ``shift`` (ShiftFunction dict) and per process its ``name``,
        ``center_log10_tau``, ``width_decades``, ``weight``.
    """
    return {
        "E_inf_MPa": spec.E_inf,
        "shift": spec.shift.to_dict(),
        "processes": [
            {
                "name": p.name,
                "center_log10_tau": p.center_log10_tau,
                "width_decades": p.width_decades,
                "weight": p.weight,
            }
            for p in spec.processes
        ],
    }


# --------------------------------------------------------------------------- spectrum


def _centres_widths_weights(spec):
    c = np.array([p.center_log10_tau for p in spec.processes])
    w = np.array([p.width_decades for p in spec.processes])
    m = np.array([p.weight for p in spec.processes])
    return c, w, m


def spectrum_per_decade(spec: VirtualSpecimen, log10_tau) -> np.ndarray:
    """h10(log10 tau): spectrum per decade of tau, MPa."""
    s = np.asarray(log10_tau, dtype=float)[..., None]
    c, w, m = _centres_widths_weights(spec)
    z = (s - c) / w
    dens = np.exp(-0.5 * z * z) / (w * math.sqrt(2.0 * math.pi))
    return spec.E_neq_total * np.sum(m * dens, axis=-1)


def spectrum_per_ln_tau(spec: VirtualSpecimen, tau) -> np.ndarray:
    """h(tau) per unit ln tau (paper eq. 4): the per-decade density divided by ln 10."""
    return spectrum_per_decade(spec, np.log10(np.asarray(tau, dtype=float))) / LN10


def _mass_above(spec, log10_tau) -> np.ndarray:
    """Fraction of E_neq_total carried by relaxation times above tau (no cancellation)."""
    s = np.asarray(log10_tau, dtype=float)[..., None]
    c, w, m = _centres_widths_weights(spec)
    return np.sum(m * ndtr((c - s) / w), axis=-1)


def _mass_below(spec, log10_tau) -> np.ndarray:
    s = np.asarray(log10_tau, dtype=float)[..., None]
    c, w, m = _centres_widths_weights(spec)
    return np.sum(m * ndtr((s - c) / w), axis=-1)


def cumulative_spectrum(spec: VirtualSpecimen, tau) -> np.ndarray:
    """H(tau) = E_inf + integral_{ln tau}^inf h d ln z (paper eq. 6, with E_eq as in eq. 7)."""
    return spec.E_inf + spec.E_neq_total * _mass_above(spec, np.log10(np.asarray(tau, float)))


def quadrature_nodes(spec: VirtualSpecimen, step: float = QUAD_STEP_DECADES):
    """Trapezoidal nodes s = log10 tau and the spectral mass h10(s) ds at each, MPa."""
    c, w, _ = _centres_widths_weights(spec)
    lo = float(np.min(c - QUAD_TAIL_SIGMAS * w))
    hi = float(np.max(c + QUAD_TAIL_SIGMAS * w))
    n = int(math.ceil((hi - lo) / step)) + 1
    s = np.linspace(lo, hi, n)
    ds = (hi - lo) / (n - 1)
    weights = np.full(n, ds)
    weights[[0, -1]] *= 0.5
    return s, spectrum_per_decade(spec, s) * weights


def _log10_shift(spec, T):
    if T is None:
        return np.zeros(())
    return np.asarray(spec.shift.log10a(T), dtype=float)


def _blockwise(kernel, mass, *columns):
    """sum_j mass_j kernel(col_1[i], ..., s-node j) for flat point arrays, in blocks."""
    n = columns[0].size
    out = np.empty(n)
    for start in range(0, n, _BLOCK):
        sl = slice(start, start + _BLOCK)
        out[sl] = np.sum(kernel(*(col[sl, None] for col in columns)) * mass, axis=-1)
    return out


def _exp_clipped(x):
    return np.exp(np.minimum(x, _MAX_EXPONENT))


def relaxation_modulus(spec: VirtualSpecimen, t, T=None, step: float = QUAD_STEP_DECADES):
    """Exact E(t) at temperature T (times tau a(T)); T=None: the master curve at T_ref."""
    t = np.asarray(t, dtype=float)
    log10a = _log10_shift(spec, T)
    t, log10a = np.broadcast_arrays(t, log10a)
    s, mass = quadrature_nodes(spec, step)
    with np.errstate(divide="ignore"):
        ln_t = np.log(t.ravel())

    def kernel(ln_t, ln_a):
        # t / tau' = exp(ln t - ln tau'), with ln t = -inf at t = 0 giving exp(0) = 1.
        return np.exp(-_exp_clipped(ln_t - (s + ln_a) * LN10))

    out = _blockwise(kernel, mass, ln_t, log10a.ravel())
    return spec.E_inf + out.reshape(t.shape)


def _phi(r):
    """(1 - exp(-r)) / r, accurate from r -> 0 to r -> inf."""
    small = r < 1e-8
    safe = np.where(small, 1.0, r)
    return np.where(small, 1.0 - 0.5 * r, -np.expm1(-safe) / safe)


def ramp_stress(spec: VirtualSpecimen, t, T, strain_step, rise_time, step=QUAD_STEP_DECADES):
    """Noise-free stress (MPa) for a linear strain rise to ``strain_step`` over ``rise_time``.

    Exact convolution of E at temperature T with the strain history (module docstring).
    """
    t = np.asarray(t, dtype=float)
    if np.any(t < 0):
        raise ValueError("ramp_stress: times must be >= 0 (origin at the start of the rise)")
    start = np.maximum(t - rise_time, 0.0)
    width = t - start
    log10a = np.broadcast_to(_log10_shift(spec, T), t.shape)
    s, mass = quadrature_nodes(spec, step)
    with np.errstate(divide="ignore"):
        ln_start = np.log(start.ravel())
        ln_width = np.log(width.ravel())

    def kernel(ln_start, ln_width, ln_a):
        ln_tau = (s + ln_a) * LN10
        return np.exp(-_exp_clipped(ln_start - ln_tau)) * _phi(_exp_clipped(ln_width - ln_tau))

    inner = _blockwise(kernel, mass, ln_start, ln_width, log10a.ravel()).reshape(t.shape)
    return strain_step * (width / rise_time) * (spec.E_inf + inner)


def dynamic_moduli(spec: VirtualSpecimen, omega, T, step: float = QUAD_STEP_DECADES):
    """Exact (E', E'') in MPa at angular frequency omega (rad/s) and temperature T."""
    omega = np.asarray(omega, dtype=float)
    log10a = _log10_shift(spec, T)
    log10_omega, log10a = np.broadcast_arrays(np.log10(omega), log10a)
    s, mass = quadrature_nodes(spec, step)
    shape = log10a.shape

    def kernel_storage(lw, la):
        # x^2/(1+x^2) and x/(1+x^2) with x = omega tau', written with e = 1/x or x <= 1
        # so that neither overflows for omega tau' from 1e-300 to 1e+300.
        ln_x = (lw + s + la) * LN10
        e2 = np.exp(-2.0 * np.abs(ln_x))
        return np.where(ln_x > 0, 1.0 / (1.0 + e2), e2 / (1.0 + e2))

    def kernel_loss(lw, la):
        ln_x = (lw + s + la) * LN10
        e = np.exp(-np.abs(ln_x))
        return e / (1.0 + e * e)

    flat = (log10_omega.ravel(), log10a.ravel())
    storage = spec.E_inf + _blockwise(kernel_storage, mass, *flat).reshape(shape)
    loss = _blockwise(kernel_loss, mass, *flat).reshape(shape)
    return storage, loss


# --------------------------------------------------------------------------- Prony card


def spectrum_quantile_range(spec: VirtualSpecimen, tail_mass: float = 1e-6):
    """(log10 tau_lo, log10 tau_hi) leaving ``tail_mass`` of E_neq_total outside each end."""
    c, w, _ = _centres_widths_weights(spec)
    a = float(np.min(c - 40 * w))
    b = float(np.max(c + 40 * w))
    lo = brentq(lambda s: float(_mass_below(spec, s)) - tail_mass, a, b, xtol=1e-12)
    hi = brentq(lambda s: float(_mass_above(spec, s)) - tail_mass, a, b, xtol=1e-12)
    return lo, hi


def dense_prony(spec: VirtualSpecimen, n_branches: int = 240, log10_tau_range=None) -> dict:
    """A dense Prony discretisation of the TRUTH, in the ``prony.json`` format.

    Log-uniform tau_i, descending (i = 1 at tau_max, as in eq. 8 with the typo fixed).
    Branch moduli are trapezoidal weights h10(s_i) ds, which converge geometrically for
    these analytic integrands (interior error ~exp(-2 pi 0.68 / ds), ~1e-12 for the default
    0.16-decade spacing) where cell masses would be only second order.  The spectral mass
    beyond each end is added to the end branch, and the last branch closes the sum as in
    eq. 9 (E_N = E_neq - sum_{i<N} E_i), so the branches carry E_neq_total exactly.
    Default range: the 1e-6 tail quantiles of the spectral mass; those tails (lumped, plus
    the trapezoid's end-point term) then set the accuracy: < 1e-4 relative in E(t) over
    the master curves of the shipped specimens (tests demand < 0.5 %).
    """
    if n_branches < 2:
        raise ValueError("dense_prony needs at least 2 branches")
    lo, hi = spectrum_quantile_range(spec) if log10_tau_range is None else log10_tau_range
    s = np.linspace(max(lo, hi), min(lo, hi), n_branches)
    ds = s[0] - s[1]
    E = spectrum_per_decade(spec, s) * ds
    E[[0, -1]] *= 0.5
    E[0] += spec.E_neq_total * float(_mass_above(spec, s[0]))
    E[-1] = spec.E_neq_total - np.sum(E[:-1])
    G = E / (2.0 * (1.0 + spec.nu_g))
    return {
        "T_ref": spec.T_ref,
        "shift": spec.shift.to_dict(),
        "tau": (10.0**s).tolist(),
        "E": E.tolist(),
        "G": G.tolist(),
        "E_eq": spec.E_inf,
        "G_eq": spec.E_inf / (2.0 * (1.0 + spec.nu_r)),
        "E_glassy": spec.E_glassy,
        "E_neq": spec.E_neq_total,
        "kappa": spec.kappa,
        "nu_r": spec.nu_r,
        "nu_g": spec.nu_g,
    }


# --------------------------------------------------------------------------- virtual DMA


def segment_times(protocol: RelaxationProtocol) -> np.ndarray:
    """Instrument sample times (s): stage k samples every interval_k until until_k."""
    times, start = [], 0.0
    for interval, until in protocol.sampling:
        n = int(round((until - start) / interval))
        # Integer multiples, rounded, so 0.2 * 3 prints as 0.6 on every machine.
        times.append(np.round(start + interval * np.arange(1, n + 1), 9))
        start = until
    return np.concatenate(times)


def sweep_temperatures(sweep: SweepProtocol) -> np.ndarray:
    step = sweep.heating_rate * sweep.sample_interval / 60.0
    n = int(round((sweep.T_end - sweep.T_start) / step))
    return np.round(sweep.T_start + step * np.arange(n + 1), 9)


def noise_free_segments(spec: VirtualSpecimen) -> list[dict]:
    """Per segment: set point, times, strain and exact stress (internal units)."""
    p = spec.protocol
    t = segment_times(p)
    strain = p.strain_step * np.minimum(t / p.rise_time, 1.0)
    return [
        {
            "segment": i + 1,
            "temperature": T,
            "time": t,
            "strain": strain,
            "stress": ramp_stress(spec, t, T, p.strain_step, p.rise_time),
        }
        for i, T in enumerate(p.temperatures)
    ]


def noise_free_sweep(spec: VirtualSpecimen) -> dict:
    T = sweep_temperatures(spec.sweep)
    storage, loss = dynamic_moduli(spec, 2.0 * math.pi * spec.sweep.frequency, T)
    return {"temperature": T, "storage": storage, "loss": loss}


def _fmt(x: float) -> str:
    return f"{x:g}"


def _source_line(spec):
    return f"# source: synthetic, smpvisco.synthetic.virtual seed {spec.seed} (NOT measured data)\n"


def _segment_text(spec, seg, T_read, stress_meas) -> str:
    p, u = spec.protocol, spec.protocol.units
    header = (
        f"# format: {SEGMENT_FORMAT}\n"
        f"# specimen: {spec.name}\n"
        f"# segment: {seg['segment']}\n"
        f"# temperature_setpoint [degC]: {_fmt(seg['temperature'])}\n"
        f"# strain_step [%]: {_fmt(100.0 * p.strain_step)}\n"
        f"# rise_time [s]: {_fmt(p.rise_time)}\n"
        f"# record_length [s]: {_fmt(p.record_length)}\n"
        f"# cross_section [mm^2]: {_fmt(p.cross_section)}\n"
        + _source_line(spec)
        + f"time [{u['time']}],temperature [{u['temperature']}],"
        f"strain [{u['strain']}],stress [{u['stress']}]\n"
    )
    columns = (
        seg["time"] * _TIME_FROM_S[u["time"]],
        T_read + _TEMPERATURE_OFFSET_FROM_C[u["temperature"]],
        seg["strain"] * _STRAIN_FROM_FRACTION[u["strain"]],
        stress_meas * _STRESS_FROM_MPA[u["stress"]],
    )
    rows = [f"{a:.10g},{b:.3f},{c:.7g},{d:.7g}\n" for a, b, c, d in zip(*columns, strict=True)]
    return header + "".join(rows)


def _sweep_text(spec, T_read, storage, loss) -> str:
    sw = spec.sweep
    header = (
        f"# format: {SWEEP_FORMAT}\n"
        f"# specimen: {spec.name}\n"
        f"# frequency [Hz]: {_fmt(sw.frequency)}\n"
        f"# strain_amplitude [%]: {_fmt(100.0 * sw.strain_amplitude)}\n"
        f"# heating_rate [degC/min]: {_fmt(sw.heating_rate)}\n"
        + _source_line(spec)
        + "temperature [degC],storage_modulus [MPa],loss_modulus [MPa],tan_delta [-]\n"
    )
    rows = [
        f"{T:.3f},{e1:.7g},{e2:.7g},{e2 / e1:.7g}\n"
        for T, e1, e2 in zip(T_read, storage, loss, strict=True)
    ]
    return header + "".join(rows)


def segment_filename(segment: int, T: float) -> str:
    return f"segment_{segment:02d}_{_fmt(T)}C.csv"


def generate(truth_yaml, out_dir, seed: int | None = None) -> list[Path]:
    """Write ``relaxation/segment_XX_<T>C.csv`` and ``temperature_sweep.csv`` under out_dir.

    ``truth_yaml`` is a truth file or a :class:`VirtualSpecimen` (a truth drawn by
    :func:`perturbed_truth`). ``seed`` replaces the truth's seed: another noise realisation
    of the same truth (the coverage study draws many).
    """
    spec = truth_yaml if isinstance(truth_yaml, VirtualSpecimen) else load_truth(truth_yaml)
    out_dir = Path(out_dir)
    if seed is not None:
        spec = replace(spec, seed=int(seed))
    rng = np.random.default_rng(spec.seed)
    nz = spec.noise
    force_stress_sd = nz.force_sd / spec.protocol.cross_section  # N/mm^2 = MPa
    written = []
    for seg in noise_free_segments(spec):
        n = seg["time"].size
        z_temperature = rng.standard_normal(n)
        z_relative = rng.standard_normal(n)
        z_force = rng.standard_normal(n)
        T_read = seg["temperature"] + nz.temperature_sd * z_temperature
        stress = seg["stress"] * (1.0 + nz.stress_relative_sd * z_relative)
        stress = stress + force_stress_sd * z_force
        path = out_dir / "relaxation" / segment_filename(seg["segment"], seg["temperature"])
        atomic_write_text(path, _segment_text(spec, seg, T_read, stress))
        written.append(path)

    sweep = noise_free_sweep(spec)
    m = sweep["temperature"].size
    z_temperature = rng.standard_normal(m)
    z_storage = rng.standard_normal(m)
    z_loss = rng.standard_normal(m)
    T_read = sweep["temperature"] + nz.sweep_temperature_sd * z_temperature
    storage = sweep["storage"] * (1.0 + nz.sweep_modulus_relative_sd * z_storage)
    loss = sweep["loss"] * (1.0 + nz.sweep_modulus_relative_sd * z_loss)
    path = out_dir / "temperature_sweep.csv"
    atomic_write_text(path, _sweep_text(spec, T_read, storage, loss))
    written.append(path)
    return written


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m smpvisco.synthetic.virtual",
        description="Write the synthetic DMA raw data of a virtual specimen.",
    )
    parser.add_argument("truth_yaml", help="e.g. data/reference/virtual_nafion.yaml")
    parser.add_argument("out_dir", help="e.g. data/raw/virtual_nafion")
    args = parser.parse_args(argv)
    for path in generate(args.truth_yaml, args.out_dir):
        print(path)


if __name__ == "__main__":
    main()


# --------------------------------------------------------------------------- frequency sweeps

FREQUENCY_SWEEP_HZ = tuple(float(f) for f in np.round(10.0 ** np.linspace(-1.0, 2.0, 16), 6))


def sweep_filename(segment: int, T: float) -> str:
    return f"sweep_{segment:02d}_{_fmt(T)}C.csv"


def _frequency_sweep_text(spec, segment, T_set, *, frequency, T_read, storage, loss) -> str:
    header = (
        "# format: smpvisco-dma-frequency-sweep/1\n"
        f"# specimen: {spec.name}\n"
        f"# segment: {segment}\n"
        f"# temperature_setpoint [degC]: {_fmt(T_set)}\n"
        f"# strain_amplitude [%]: {_fmt(100.0 * spec.sweep.strain_amplitude)}\n"
        + _source_line(spec)
        + "frequency [Hz],temperature [degC],storage_modulus [MPa],loss_modulus [MPa],"
        "tan_delta [-]\n"
    )
    rows = [
        f"{f:.6g},{T:.3f},{e1:.7g},{e2:.7g},{e2 / e1:.7g}\n"
        for f, T, e1, e2 in zip(frequency, T_read, storage, loss, strict=True)
    ]
    return header + "".join(rows)


def generate_frequency_sweeps(
    truth_yaml, out_dir, *, frequencies_hz=FREQUENCY_SWEEP_HZ, temperatures=None
) -> list[Path]:
    """Write isothermal frequency sweeps ``sweep_XX_<T>C.csv`` of a virtual specimen.

    E', E'' are the exact dynamic moduli (:func:`dynamic_moduli`) at each set point (default:
    the relaxation protocol's temperatures) and frequency (default 0.1-100 Hz, 5 per decade,
    as instruments programme a sweep), with the truth's sweep noise: multiplicative
    ``sweep_modulus_relative_sd`` on E' and E'' independently and ``sweep_temperature_sd_C``
    on the temperature read-out. The draws come from ``default_rng([seed, 1])`` (a stream
    apart from the relaxation segments'), per sweep in order: temperature, E', E''.

    Parameters
    ----------
    truth_yaml : str or Path
        The specimen's truth file.
    out_dir : str or Path
        Folder for the sweep files.
    frequencies_hz : sequence of float
        Frequencies of each sweep (Hz).
    temperatures : sequence of float, optional
        Set points (degC).

    Returns
    -------
    list of Path
        The files written.
    """
    spec = load_truth(truth_yaml)
    temperatures = spec.protocol.temperatures if temperatures is None else temperatures
    frequency = np.asarray(frequencies_hz, dtype=float)
    rng = np.random.default_rng([spec.seed, 1])
    nz = spec.noise
    written = []
    for k, T in enumerate(temperatures, 1):
        storage, loss = dynamic_moduli(spec, 2.0 * math.pi * frequency, float(T))
        T_read = T + nz.sweep_temperature_sd * rng.standard_normal(frequency.size)
        storage = storage * (
            1.0 + nz.sweep_modulus_relative_sd * rng.standard_normal(frequency.size)
        )
        loss = loss * (1.0 + nz.sweep_modulus_relative_sd * rng.standard_normal(frequency.size))
        path = Path(out_dir) / sweep_filename(k, float(T))
        text = _frequency_sweep_text(
            spec, k, float(T), frequency=frequency, T_read=T_read, storage=storage, loss=loss
        )
        atomic_write_text(path, text)
        written.append(path)
    return written


def generate_master_curve(
    truth_yaml, out_dir, *, log10_t_range=(-7.0, 8.0), points_per_decade=10, T_ref=None
) -> list[Path]:
    """Write ``master_curve.csv`` (E(t) at T_ref) and ``shift_factors.csv`` of a specimen.

    What other software exports after shifting: the relaxation modulus at T_ref on a log
    grid of reduced time, in the protocol's time and stress units ("Time (min)",
    "E(t) (Pa)"), with the segments' multiplicative stress noise; and the shift factors
    log10 a(T) - log10 a(T_ref) at the relaxation set points, with noise of 0.01 decade
    (standard deviation written beside each). Draws from ``default_rng([seed, 2])``: the
    moduli, then the shift factors.

    Parameters
    ----------
    truth_yaml : str or Path
        The specimen's truth file.
    out_dir : str or Path
        Folder for the two files.
    log10_t_range : (float, float)
        Reduced-time span (s, log10).
    points_per_decade : int
        Grid density.
    T_ref : float, optional
        Reference temperature (default the truth's).

    Returns
    -------
    list of Path
    """
    spec = load_truth(truth_yaml)
    T_ref = spec.T_ref if T_ref is None else float(T_ref)
    rng = np.random.default_rng([spec.seed, 2])
    lo, hi = log10_t_range
    log10_t = np.linspace(lo, hi, int(round((hi - lo) * points_per_decade)) + 1)
    E = relaxation_modulus(spec, 10.0**log10_t, T_ref)
    E = E * (1.0 + spec.noise.stress_relative_sd * rng.standard_normal(E.size))
    u = spec.protocol.units
    T = np.asarray(spec.protocol.temperatures, dtype=float)
    log10a = spec.shift.log10a(T) - spec.shift.log10a(T_ref)
    std = np.full(T.size, 0.01)
    log10a_noisy = log10a + std * rng.standard_normal(T.size)
    head = f"# specimen: {spec.name}\n# T_ref [degC]: {_fmt(T_ref)}\n" + _source_line(spec)
    master = (
        head
        + f"Time ({u['time']}),E(t) ({u['stress']})\n"
        + "".join(
            f"{t * _TIME_FROM_S[u['time']]:.8g},{e * _STRESS_FROM_MPA[u['stress']]:.7g}\n"
            for t, e in zip(10.0**log10_t, E, strict=True)
        )
    )
    factors = (
        head
        + "temperature [degC],log10_aT,log10_aT_std\n"
        + "".join(f"{a:g},{b:.6f},{c:g}\n" for a, b, c in zip(T, log10a_noisy, std, strict=True))
    )
    out_dir = Path(out_dir)
    written = [out_dir / "master_curve.csv", out_dir / "shift_factors.csv"]
    atomic_write_text(written[0], master)
    atomic_write_text(written[1], factors)
    return written
