"""What the truth's material does: spectra, relaxation modulus, ramp stress, dynamic moduli.

``T=None`` in the functions below means the unshifted spectrum, i.e. the master curve at
T_ref.

A thermorheologically complex truth (each process with its own shift law,
:mod:`smpvisco.synthetic.truth_file`) responds as the sum of its shift groups
(:func:`_groupwise`): each group a simple truth of its own processes, with its law, its share
of E_neq_total and no E_inf, which is added once. Every response below is linear in the
spectrum, so the sum is exact.

Notes
-----
Spectrum per unit ln tau (paper eqs. 4, 5) is h10 / ln 10, and the cumulative spectrum
including E_inf (paper eqs. 6, 7, 9) is
``H(tau) = E_inf + E_neq_total sum_k w_k Phi((c_k - log10 tau) / sigma_k)``.

Stress-relaxation segment (paper Sec. 2.1.1): strain rises linearly from 0 to eps0 over
t_r, then is held. The stress is the exact Boltzmann convolution::

    sigma(t) = (eps0 / t_r) integral_{a}^{t} E_T(v) dv,   a = max(0, t - t_r),  D = t - a

which per exponential has the closed form ``tau' e^{-a/tau'} (1 - e^{-D/tau'})
= D e^{-a/tau'} phi(D/tau')`` with ``phi(r) = (1 - e^{-r}) / r`` (evaluated without
cancellation), so ``sigma = eps0 (D/t_r) [E_inf + integral h10 e^{-a/tau'} phi(D/tau') ds]``.

Temperature sweep (paper Sec. 2.1.2, eq. 11 with a continuous spectrum)::

    E'  = E_inf + integral h10(s) x^2 / (1 + x^2) ds,   E'' = integral h10(s) x / (1 + x^2) ds,
    x = omega 10^s a(T)

evaluated quasi-statically at each sample temperature of the heating ramp.

Quadrature over s: the trapezoidal rule on a uniform grid from min(c_k - 10 sigma_k) to
max(c_k + 10 sigma_k). The integrands are analytic in s and decay at both ends, where the
trapezoidal rule converges geometrically: the nearest complex singularity (the poles of the
Debye kernels at Im s = +-pi / (2 ln 10)) bounds the error by
exp(-2 pi Im s / ds). Every kernel lies in [0, 1], so the tail cut adds an absolute error
below 2 Phi(-10) E_neq_total (relative accuracy is lost only for values that small, e.g.
E'' deep in the glass). tests/test_virtual.py checks the grid against one twice as fine.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from smpvisco.synthetic.truth_file import VirtualSpecimen

LN10 = math.log(10.0)


# Trapezoidal step in log10(tau) and the Gaussian tail cut (see module docstring).
QUAD_STEP_DECADES = 0.05


QUAD_TAIL_SIGMAS = 10.0


# Largest exponent handed to exp(); exp(-e^700) is 0 in double precision anyway.
_MAX_EXPONENT = 700.0


# Points per vectorised block: bounds the (points x quadrature nodes) work array.
_BLOCK = 4096


def centres_widths_weights(spec):
    c = np.array([p.center_log10_tau for p in spec.processes])
    w = np.array([p.width_decades for p in spec.processes])
    m = np.array([p.weight for p in spec.processes])
    return c, w, m


def spectrum_per_decade(spec: VirtualSpecimen, log10_tau) -> np.ndarray:
    """h10(log10 tau): spectrum per decade of tau, MPa."""
    s = np.asarray(log10_tau, dtype=float)[..., None]
    c, w, m = centres_widths_weights(spec)
    z = (s - c) / w
    dens = np.exp(-0.5 * z * z) / (w * math.sqrt(2.0 * math.pi))
    return spec.E_neq_total * np.sum(m * dens, axis=-1)


def spectrum_per_ln_tau(spec: VirtualSpecimen, tau) -> np.ndarray:
    """h(tau) per unit ln tau (paper eq. 4): the per-decade density divided by ln 10."""
    return spectrum_per_decade(spec, np.log10(np.asarray(tau, dtype=float))) / LN10


def _mass_above(spec, log10_tau) -> np.ndarray:
    """Fraction of E_neq_total carried by relaxation times above tau (no cancellation)."""
    s = np.asarray(log10_tau, dtype=float)[..., None]
    c, w, m = centres_widths_weights(spec)
    from scipy.special import ndtr

    return np.sum(m * ndtr((c - s) / w), axis=-1)


def _mass_below(spec, log10_tau) -> np.ndarray:
    s = np.asarray(log10_tau, dtype=float)[..., None]
    c, w, m = centres_widths_weights(spec)
    from scipy.special import ndtr

    return np.sum(m * ndtr((s - c) / w), axis=-1)


def cumulative_spectrum(spec: VirtualSpecimen, tau) -> np.ndarray:
    """H(tau) = E_inf + integral_{ln tau}^inf h d ln z (paper eq. 6, with E_eq as in eq. 7)."""
    return spec.E_inf + spec.E_neq_total * _mass_above(spec, np.log10(np.asarray(tau, float)))


def quadrature_nodes(spec: VirtualSpecimen, step: float = QUAD_STEP_DECADES):
    """Trapezoidal nodes s = log10 tau and the spectral mass h10(s) ds at each, MPa."""
    c, w, _ = centres_widths_weights(spec)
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


def _group_truths(spec: VirtualSpecimen) -> list[VirtualSpecimen]:
    """A complex truth's shift groups, each a simple truth with E_inf = 0: its law, its
    processes (weights renormalised) and its share of E_neq_total."""
    out = []
    for law, members in spec.shift_groups():
        share = sum(p.weight for p in members)
        processes = tuple(replace(p, weight=p.weight / share, shift=None) for p in members)
        out.append(
            replace(
                spec,
                shift=law,
                E_inf=0.0,
                E_neq_total=spec.E_neq_total * share,
                processes=processes,
            )
        )
    return out


def _groupwise(response, spec: VirtualSpecimen, *args, **kwargs):
    """``response`` of a complex truth: the sum over its shift groups (module docstring)."""
    parts = [response(group, *args, **kwargs) for group in _group_truths(spec)]
    if isinstance(parts[0], tuple):
        return tuple(sum(p[i] for p in parts) for i in range(len(parts[0])))
    return sum(parts)


def relaxation_modulus(spec: VirtualSpecimen, t, T=None, step: float = QUAD_STEP_DECADES):
    """Exact E(t) at temperature T (times tau a(T)); T=None: the master curve at T_ref."""
    if not spec.thermorheologically_simple:
        return spec.E_inf + _groupwise(relaxation_modulus, spec, t, T, step)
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
    if not spec.thermorheologically_simple:
        width = t - np.maximum(t - rise_time, 0.0)
        parts = _groupwise(ramp_stress, spec, t, T, strain_step, rise_time, step)
        return strain_step * (width / rise_time) * spec.E_inf + parts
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
    if not spec.thermorheologically_simple:
        storage, loss = _groupwise(dynamic_moduli, spec, omega, T, step)
        return spec.E_inf + storage, loss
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


def spectrum_quantile_range(spec: VirtualSpecimen, tail_mass: float = 1e-6):
    """(log10 tau_lo, log10 tau_hi) leaving ``tail_mass`` of E_neq_total outside each end."""
    c, w, _ = centres_widths_weights(spec)
    a = float(np.min(c - 40 * w))
    b = float(np.max(c + 40 * w))
    # scipy imported in the functions that use it: the strip jobs on an identified card
    # import this module but call none of them, and load no scipy.optimize or special
    from scipy.optimize import brentq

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

    A thermorheologically complex truth has no such card (a card carries one shift law):
    ``ValueError``.
    """
    spec.single_shift("dense_prony", "a Prony card with one shift law does not represent it")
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
