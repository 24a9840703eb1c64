"""Figures of the physical consistency checks and of the choice of N.

Each function takes in-memory results and returns a matplotlib Figure (file I/O in the
scripts):

- :func:`kramers_kronig_figure`: measured E' and E'' with the E'' a fit of E' alone implies
  and the E' a fit of E'' alone implies (:mod:`smpvisco.identification.kramers_kronig`);
- :func:`van_gurp_palmen_figure`: phase angle against |E*|, one colour per isotherm, beside
  each isotherm's RMS distance from the master curve
  (:mod:`smpvisco.identification.superposition`);
- :func:`n_choice_figure`: RMS against N on the measured points with the noise level, and
  the card's moduli against tau, with a Tikhonov spectrum beside them when given
  (:mod:`smpvisco.identification.n_choice`).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from smpvisco.identification.n_choice import DISCREPANCY_FACTOR  # noqa: E402


def _colours(values):
    values = np.asarray(values, dtype=float)
    span = np.ptp(values) or 1.0
    return plt.cm.coolwarm((values - values.min()) / span)


def _per_decade(tau) -> float:
    tau = np.asarray(tau, dtype=float)
    return (tau.size - 1) / max(float(np.ptp(np.log10(tau))), 1e-300) if tau.size > 1 else 1.0


def kramers_kronig_figure(log10_omega, log10_storage, log10_loss, check: dict, *, title=""):
    """Measured E', E'' and what a fit of the other one alone implies (two panels)."""
    order = np.argsort(log10_omega)
    lw = np.asarray(log10_omega, float)[order]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    panels = (
        ("from_storage", "E''", np.asarray(log10_loss, float)[order], "fit of E' alone"),
        ("from_loss", "E'", np.asarray(log10_storage, float)[order], "fit of E'' alone"),
    )
    for ax, (key, name, measured, label) in zip(axes, panels, strict=True):
        rec = check[key]
        ax.plot(lw, measured, ".", ms=3, color="0.4", label=f"measured {name}")
        ax.plot(lw, np.asarray(rec["predicted"])[order], "-", color="C3", label=f"{label}")
        ax.set_xlabel("log10 reduced angular frequency [rad/s]")
        ax.set_ylabel(f"log10 {name} [MPa]")
        ax.set_title(
            f"{name} implied by the {label}: RMS {rec['predicted_rms_log10']:.3f} decades",
            fontsize=9,
        )
        ax.legend(fontsize=8)
    verdict = "consistent" if check["consistent"] else "NOT Kramers-Kronig consistent"
    fig.suptitle(f"{title} Kramers-Kronig check: {verdict}".strip(), fontsize=10)
    return fig


def not_applicable_figure(text: str):
    """A figure that says why a check was not made (the workflow's output still exists)."""
    fig, ax = plt.subplots(figsize=(6, 1.5))
    ax.axis("off")
    ax.text(0.5, 0.5, f"not applicable: {text}", ha="center", va="center", fontsize=10)
    return fig


def van_gurp_palmen_figure(vgp, residuals, *, title=""):
    """(a) phase angle against log10 |E*| per isotherm (when E'' was measured); (b) the RMS
    distance of each isotherm from the master curve, per channel."""
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    _residual_bars(ax_b, residuals)
    fig.suptitle(f"{title} superposition".strip(), fontsize=10)
    if vgp is None:
        ax_a.axis("off")
        ax_a.text(0.5, 0.5, "van Gurp-Palmen: needs E' and E''", ha="center", va="center")
        return fig
    groups = list(vgp.groupby("segment", sort=False))
    temps = [float(g["temperature_C"].mean()) for _, g in groups]
    for (_, g), colour in zip(groups, _colours(temps), strict=True):
        g = g.sort_values("log10_complex")
        ax_a.plot(g["log10_complex"], g["phase_deg"], ".-", ms=3, lw=0.8, color=colour)
    sm = plt.cm.ScalarMappable(cmap="coolwarm", norm=plt.Normalize(min(temps), max(temps)))
    fig.colorbar(sm, ax=ax_a, label="temperature [degC]")
    ax_a.set_xlabel("log10 |E*| [MPa]")
    ax_a.set_ylabel("phase angle delta [deg]")
    ax_a.set_title("van Gurp-Palmen: one curve if thermorheologically simple", fontsize=9)
    return fig


_CHANNEL_NAMES = {
    "rms_log10_storage": "E'",
    "rms_log10_loss": "E''",
    "rms_log10_complex": "|E*|",
    "rms_log10_E": "E(t)",
}


def _residual_bars(ax, residuals):
    columns = [c for c in _CHANNEL_NAMES if c in residuals]
    T = residuals["temperature_C"].to_numpy(float)
    width = 0.8 * (np.min(np.diff(np.sort(T))) if T.size > 1 else 1.0) / max(len(columns), 1)
    for k, column in enumerate(columns):
        ax.bar(T + k * width, residuals[column], width=width, label=_CHANNEL_NAMES[column])
    ax.set_xlabel("isotherm temperature [degC]")
    ax.set_ylabel("RMS log10 distance from the master curve")
    ax.legend(fontsize=8)


def n_choice_figure(choice, card_E, card_tau, smooth=None, *, title=""):
    """(a) RMS against N on the measured points, the noise and the N chosen; (b) G_i."""
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    n, rms = np.array(choice.rms_curve).T
    ax_a.plot(n, rms, "o-", ms=3, label="fit to the measured points")
    ax_a.axhline(choice.noise_log10, color="0.4", ls="--", label="noise level sigma")
    ax_a.axhline(DISCREPANCY_FACTOR * choice.noise_log10, color="0.6", ls=":", label="1.1 sigma")
    ax_a.axvline(choice.n_terms, color="C3", lw=0.8, label=f"N = {choice.n_terms}")
    ax_a.set_yscale("log")
    ax_a.set_xlabel("number of terms N")
    ax_a.set_ylabel("RMS log10 modulus")
    ax_a.legend(fontsize=8)
    # per decade of tau, so that grids of different density compare
    density = _per_decade(card_tau)
    ax_b.loglog(card_tau, np.maximum(card_E * density, 1e-300), "o-", ms=3, label="card E_i")
    if smooth is not None:
        ax_b.loglog(
            smooth.tau,
            np.maximum(smooth.E * _per_decade(smooth.tau), 1e-300),
            ".-",
            ms=2,
            label=f"Tikhonov ({smooth.rule}), roughness {smooth.roughness_log10:.2f}",
        )
    ax_b.set_xlabel("tau [s]")
    ax_b.set_ylabel("E_i x terms per decade [MPa]")
    ax_b.legend(fontsize=8)
    fig.suptitle(f"{title} number of terms".strip(), fontsize=10)
    return fig
