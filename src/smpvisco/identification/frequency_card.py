"""The least-squares card of frequency inputs: fitted to the shifted sweeps' E' and/or E''.

:func:`frequency_card` is the frequency route of
:func:`smpvisco.identification.card_choice.card_from_config`: the card is fitted to the
measured points themselves (the shifted sweeps), N chosen on them at their noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smpvisco.core.errors import InputError
from smpvisco.identification.frequency_prony import (
    FrequencyFit,
    fit_complex_prony,
    fit_frequency_prony,
    measured,
)
from smpvisco.identification.kramers_kronig import best_E_eq, log_nnls, prony_design
from smpvisco.identification.least_squares_grid import prony_grid
from smpvisco.identification.n_choice import (
    DISCREPANCY_FACTOR,
    AutoTerms,
    n_range,
    plateau_index,
    roughness,
    select_on_noise,
)
from smpvisco.identification.prony_fit import LeastSquaresProny, material_card
from smpvisco.identification.superposition import noise_level

FIT_TARGETS = ("both", "storage", "loss")


@dataclass(frozen=True, eq=False)
class FrequencyCard:
    """The card, its fit, RMS against N on the fitted channels, and how N was chosen."""

    series: object  # PronySeries
    fit: object  # FrequencyFit
    rms_curve: list  # [(N, rms), ...]
    n_terms: int
    fit_to: str
    noise_log10: float
    reached_noise: bool

    def record(self) -> dict:
        return {
            "fit_to": self.fit_to,
            "rms_log10_storage": _finite_or_none(self.fit.rms_log10_storage),
            "rms_log10_loss": _finite_or_none(self.fit.rms_log10_loss),
            "rms_log10_complex": _finite_or_none(self.fit.rms_log10_complex),
            "noise_log10": self.noise_log10,
            "reached_noise": self.reached_noise,
            "roughness_log10": roughness(self.fit.E),
        }


def _finite_or_none(x):
    return float(x) if x is not None and math.isfinite(x) else None


def frequency_card(
    lsq: LeastSquaresProny, master_frequency, log10_t, *, section: dict, margin_decades=0.0
):
    """The least-squares card fitted to the shifted sweeps' E' and/or E'' (frequency inputs).

    On the tau grid of the time-domain route (same span rule). ``section["fit_to"]``:
    ``both`` fits log10 E' and log10 E'' jointly; ``storage`` (or ``loss``) fits that one
    alone, and the other is what the card implies, its RMS against the measured one reported
    (a loss fit takes E_eq >= 0 from E', which E'' does not carry; from E'' alone E_eq is 0).
    With one of E', E'' measured, ``both`` fits that one; |E*| alone is fitted as |E*|
    (:func:`smpvisco.identification.frequency_prony.fit_complex_prony`). N is ``n_terms`` or, for
    ``auto``, chosen on these measured points: ``target``, the smallest N whose RMS meets the
    target, else the smallest within ``PLATEAU_FRACTION`` of the lowest RMS; ``bic`` on the
    residuals; ``discrepancy``, the smallest N at 1.1 x the points' noise (their scatter
    about the model-free master curve, :func:`smpvisco.identification.superposition.
    noise_level`), else the plateau (:mod:`smpvisco.identification.n_choice`). E_eq is always
    fitted here: the smallest measured modulus of a frequency master curve is E' at the
    lowest reduced frequency, which lies above the equilibrium modulus. Relaxation times are
    not refined.

    Parameters
    ----------
    lsq : LeastSquaresProny
        The time-domain least-squares result (Poisson's ratios, shift, T_ref).
    master_frequency : pandas.DataFrame
        ``log10_omega_reduced, log10_storage, log10_loss`` (``log10_loss`` NaN: not measured).
    log10_t : array_like
        Reduced times of the time-domain master curve (the tau span).
    section : dict
        ``prony_least_squares`` (``n_terms``, ``auto``, ``fit_to``).
    margin_decades : float
        As for the time-domain grid.

    Returns
    -------
    FrequencyCard
    """
    s = lsq.series
    log10_t = np.asarray(log10_t, dtype=float)
    fit_to = _fit_target(section, master_frequency)
    auto = AutoTerms.from_mapping(section.get("auto"))
    n_terms = section.get("n_terms", "auto")
    candidates = (
        n_range(log10_t, auto.max_per_decade, auto.n_min) if n_terms == "auto" else [int(n_terms)]
    )
    channels = ("log10_storage", "log10_loss") if fit_to == "both" else (f"log10_{fit_to}",)
    noise = noise_level(master_frequency, channels)
    curve, fits, bic = [], [], []
    m = len(channels) * len(master_frequency)
    points = _points(master_frequency)
    for n in candidates:
        fit = _channel_fit(points, prony_grid(log10_t, n, margin_decades), fit_to)
        rms = _fitted_rms(fit, fit_to)
        curve.append((n, rms))
        fits.append(fit)
        bic.append(m * math.log(max(rms**2, 1e-300)) + (n + 1) * math.log(m))
        if n_terms == "auto" and auto.criterion == "target" and rms <= auto.target_rms_log10E:
            break
    k = len(fits) - 1
    if n_terms == "auto" and auto.criterion == "bic":
        k = int(np.argmin(bic))
    elif n_terms == "auto" and auto.criterion == "discrepancy":
        k = select_on_noise(curve, noise, "discrepancy", m)[0]
    elif n_terms == "auto" and curve[-1][1] > auto.target_rms_log10E:
        k = plateau_index(curve)
    fit = fits[k]
    series = material_card(fit, shift=s.shift, T_ref=s.T_ref, nu_rubbery=s.nu_r, nu_glassy=s.nu_g)
    reached = bool(curve[k][1] <= DISCREPANCY_FACTOR * noise)
    return FrequencyCard(series, fit, curve, curve[k][0], fit_to, noise, reached)


def _fit_target(section, master_frequency) -> str:
    fit_to = section.get("fit_to", "both")
    if fit_to not in FIT_TARGETS:
        raise InputError("prony_least_squares", f"unknown fit_to {fit_to!r}", "fit_to")
    found = measured(master_frequency)
    if found == ("complex",):
        return "complex"  # |E*| alone was measured: the card is fitted to it
    if fit_to == "both" and len(found) == 1:
        return found[0]  # one of E', E'' alone: the card is fitted to it
    if fit_to != "both" and fit_to not in found:
        raise InputError(
            "prony_least_squares", f"fit_to: {fit_to} needs the measured {fit_to} modulus", "fit_to"
        )
    return fit_to


def _fitted_rms(fit, fit_to) -> float:
    if fit_to == "both":
        return math.sqrt(0.5 * (fit.rms_log10_storage**2 + fit.rms_log10_loss**2))
    return getattr(fit, f"rms_log10_{fit_to}")


def _points(master_frequency) -> dict:
    """The shifted points' columns as arrays (read once, not once per N)."""
    names = ("log10_omega_reduced", "log10_storage", "log10_loss", "log10_complex")
    return {c: master_frequency[c].to_numpy(float) for c in names if c in master_frequency}


def _channel_fit(points, tau, fit_to):
    """The Prony fit on the chosen channels; the other channel's RMS is that of the
    modulus the card implies (NaN where it was not measured)."""
    lw, ys, yl = points["log10_omega_reduced"], points["log10_storage"], points["log10_loss"]
    if fit_to == "both":
        return fit_frequency_prony(lw, ys, yl, tau)
    if fit_to == "complex":
        return fit_complex_prony(lw, points["log10_complex"], tau)
    S, L = prony_design(10.0**lw, tau)
    if fit_to == "storage":
        x, _ = log_nnls(S, ys)
        E_eq, E = float(x[0]), x[1:]
    else:  # E_eq from E' where it was measured; E'' alone carries none (0)
        x, _ = log_nnls(L[:, 1:], yl)
        E_eq, E = (best_E_eq(S[:, 1:] @ x, ys) if np.all(np.isfinite(ys)) else 0.0), x
    full = np.concatenate([[E_eq], E])
    implied_s, implied_l = (np.log10(np.maximum(A @ full, 1e-300)) for A in (S, L))

    def rms(a, b):
        return float(np.sqrt(np.mean((a - b) ** 2))) if np.all(np.isfinite(b)) else math.nan

    return FrequencyFit(tau, E, E_eq, rms(implied_s, ys), rms(implied_l, yl))
