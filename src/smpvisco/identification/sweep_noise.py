"""The measured noise of frequency sweeps: per sweep and channel, and the channels' correlation.

Each channel's sigma is the residual standard deviation about a smooth polynomial in
log10(1/omega) of degree <= 5 (:func:`smooth_polynomial`), the same model the frequency
shift (:mod:`smpvisco.identification.shift.frequency`) weights its pairs with; the ingest
report and the consistency checks read it without the shift.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError


def smooth_polynomial(x, y):
    return np.polynomial.Polynomial.fit(x, y, min(5, x.size - 2))


def polynomial_noise(x, y, fit=None) -> float:
    """Residual standard deviation of y about its smooth polynomial (``fit``: that
    polynomial, already fitted)."""
    fit = smooth_polynomial(x, y) if fit is None else fit
    return math.sqrt(float(np.sum((y - fit(x)) ** 2)) / max(x.size - fit.degree() - 1, 1))


def measured_channels(frame: pd.DataFrame) -> tuple[str, ...]:
    """The modulus columns that were measured: E' and/or E'' (``loss_MPa`` all NaN: E'
    alone), else |E*| alone (``complex_MPa``), which the sweeps are then shifted on."""

    def measured(c):
        return c in frame and frame[c].notna().all()

    channels = tuple(c for c in ("storage_MPa", "loss_MPa") if measured(c))
    if not channels and measured("complex_MPa"):
        channels = ("complex_MPa",)
    if not channels:
        raise InputError("frequency sweeps", "no modulus measured: give E', E'' or |E*|")
    return channels


def sweep_noise(frame: pd.DataFrame) -> dict:
    """Per-sweep, per-channel noise of log10 E' and log10 E'' (the shift's own estimate).

    sigma of each channel is the residual standard deviation about the smooth polynomial
    in log10(1/omega) that the shift uses (degree <= 5, :func:`shift_sweeps`); the
    correlation of the two channels' residuals at the same points is pooled over all
    sweeps (E' and E'' come from one amplitude ratio and one phase angle, so their errors
    need not be independent).

    Parameters
    ----------
    frame : pandas.DataFrame
        ``segment, omega_rad_s, storage_MPa, loss_MPa``.

    Returns
    -------
    dict
        ``sweeps``: per sweep ``segment``, ``noise_log10_storage``, ``noise_log10_loss``;
        ``correlation``: the pooled residual correlation of the two channels.
    """
    sweeps, residuals = [], []
    channels = measured_channels(frame)
    both = len(channels) == 2
    for label, g in frame.groupby("segment", sort=False):
        x = -np.log10(g["omega_rad_s"].to_numpy(float))
        if not both:  # one modulus alone: its noise, NaN for the others, no correlation
            sweeps.append(
                {
                    "segment": str(label),
                    "noise_log10_storage": float("nan"),
                    "noise_log10_loss": float("nan"),
                    "noise_log10_" + channels[0].removesuffix("_MPa"): polynomial_noise(
                        x, np.log10(g[channels[0]].to_numpy(float))
                    ),
                }
            )
            continue
        y = [np.log10(g[c].to_numpy(float)) for c in ("storage_MPa", "loss_MPa")]
        fits = [smooth_polynomial(x, channel) for channel in y]
        r = [channel - fit(x) for channel, fit in zip(y, fits, strict=True)]
        residuals.append(np.vstack(r))
        sweeps.append(
            {
                "segment": str(label),
                "noise_log10_storage": polynomial_noise(x, y[0], fits[0]),
                "noise_log10_loss": polynomial_noise(x, y[1], fits[1]),
            }
        )
    if not both:
        return {"sweeps": sweeps, "correlation": 0.0}
    r = np.hstack(residuals)
    scale = math.sqrt(float(r[0] @ r[0]) * float(r[1] @ r[1]))
    return {"sweeps": sweeps, "correlation": float(r[0] @ r[1]) / scale if scale > 0 else 0.0}
