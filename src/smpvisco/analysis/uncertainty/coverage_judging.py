"""Judging a band against the truth: inside or not, and by how much (signed margins)."""

from __future__ import annotations

import numpy as np


def _inside(lo, hi, truth) -> list[bool]:
    lo, hi, truth = (np.asarray(v, dtype=float) for v in (lo, hi, truth))
    return ((lo <= truth) & (truth <= hi)).tolist()


def judge(band: dict, truth: dict, levels) -> dict:
    """Per quantity, band kind and level: is the truth inside (per point; None if the band
    has zero width by construction)? Inside exactly where :func:`band_margins` is >= 0
    (a NaN margin, from a NaN edge or truth, is not inside)."""
    return {
        key: {
            name: [None if m is None else bool(m >= 0) for m in margins]
            for name, margins in entry.items()
        }
        for key, entry in band_margins(band, truth, levels).items()
    }


def band_margins(band: dict, truth: dict, levels) -> dict:
    """Per quantity, band kind and level: how far inside its band the truth lies.

    The signed distance min(truth - lo, hi - truth), in the quantity's units: >= 0 exactly
    where :func:`judge` says covered, negative by how much the band misses; None where the
    band has zero width by construction. For a total band centred on the card it is
    total_error + noise half-width - |card - truth|: the margin by which the bound holds.

    Parameters
    ----------
    band : dict
        Per quantity ``lo_<pct>``, ``hi_<pct>``, ``total_lo_<pct>``, ``total_hi_<pct>``
        (``total_bands.with_total_bands``).
    truth : dict
        Per quantity, the truth on the same points (:func:`truth_values`).
    levels : sequence of float
        Band levels.

    Returns
    -------
    dict
        As :func:`judge`, with the margins (float or None) instead of booleans.
    """
    out = {}
    for key, values in truth.items():
        values = np.asarray(values, dtype=float)
        entry = {}
        for level in levels:
            pct = int(round(100 * level))
            for kind, prefix in (("noise", ""), ("total", "total_")):
                lo = np.asarray(band[key][f"{prefix}lo_{pct}"], dtype=float)
                hi = np.asarray(band[key][f"{prefix}hi_{pct}"], dtype=float)
                margin = np.minimum(values - lo, hi - values)
                entry[f"{kind}_{pct}"] = [
                    None if width == 0 else float(m)
                    for m, width in zip(margin, hi - lo, strict=True)
                ]
        out[key] = entry
    return out
