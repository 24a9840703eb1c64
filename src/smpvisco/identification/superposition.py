"""Thermorheological simplicity of shifted frequency sweeps: do the isotherms superpose?

Three measures on the sweeps (``segment, temperature_C`` and either the raw moduli or the
shifted ``log10_omega_reduced, log10_storage, log10_loss`` of a master curve):

- :func:`adjacent_mismatch`: for each pair of neighbouring isotherms (by temperature), the
  RMS difference of log10 E' and of log10 E'' in the overlap of their reduced frequencies,
  each sweep linearly interpolated (in log-log) at the other's points inside the overlap.
  Its mean over the pairs compares sets of shift factors on the same sweeps (ours against
  another program's); a pair without overlap counts as missing, not as zero.
- :func:`isotherm_residuals`: each isotherm's RMS distance from the master curve, a
  least-squares cubic spline through all shifted points with knots at quantiles of the
  reduced frequency (one knot per ``points_per_knot`` points, so no knot interval is
  empty); the spline is the master curve as the data define it, free of any model.
- :func:`van_gurp_palmen`: phase angle delta = atan(E''/E') against log10 |E*|, per isotherm.
  It needs no shift factor: for a thermorheologically simple material every isotherm lies
  on one curve. :func:`vgp_mismatch` measures each neighbour pair's distance in delta
  (degrees) where their |E*| ranges overlap.

:func:`superposition_warning` names the isotherms that do not superpose: with each sweep's
own measurement noise given (the residual about its smooth polynomial, as the shift uses),
those whose distance from the master curve exceeds ``NOISE_FACTOR`` x that noise; without
it, those above ``OUTLIER_FACTOR`` x the median isotherm's distance. Either way only
distances above ``RESIDUAL_FLOOR_DECADES`` are named (below 0.02 decade, 5 %, differences are
at the level of DMA reproducibility). A sweep three times farther from the master curve than
from its own smooth fit does not share the others' shape; four times the median singles out
one bad sweep among good ones. :func:`noise_level` pools the distances over all points:
the level no smooth master curve gets below.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

OUTLIER_FACTOR = 4.0
NOISE_FACTOR = 3.0
RESIDUAL_FLOOR_DECADES = 0.02
CHANNELS = ("log10_storage", "log10_loss")


def _by_temperature(frame: pd.DataFrame):
    groups = [(str(k), g) for k, g in frame.groupby("segment", sort=False)]
    return sorted(groups, key=lambda kg: float(kg[1]["temperature_C"].mean()))


def _overlap_difference(xa, ya, xb, yb) -> np.ndarray:
    """Differences ya - yb in the overlap, each curve interpolated at the other's points."""
    oa, ob = np.argsort(xa), np.argsort(xb)
    xa, ya, xb, yb = xa[oa], ya[oa], xb[ob], yb[ob]
    lo, hi = max(xa[0], xb[0]), min(xa[-1], xb[-1])
    if hi <= lo:
        return np.empty(0)
    ia = (xa >= lo) & (xa <= hi)
    ib = (xb >= lo) & (xb <= hi)
    return np.concatenate([ya[ia] - np.interp(xa[ia], xb, yb), np.interp(xb[ib], xa, ya) - yb[ib]])


def adjacent_mismatch(master: pd.DataFrame) -> pd.DataFrame:
    """RMS of log10 E' and log10 E'' between neighbouring isotherms in their overlap.

    Parameters
    ----------
    master : pandas.DataFrame
        ``segment, temperature_C, log10_omega_reduced, log10_storage, log10_loss``.

    Returns
    -------
    pandas.DataFrame
        ``segment_low, segment_high, T_low, T_high, n_overlap, rms_log10_storage,
        rms_log10_loss`` (NaN where the pair does not overlap).
    """
    groups = _by_temperature(master)
    rows = []
    for (la, a), (lb, b) in zip(groups[:-1], groups[1:], strict=True):
        xa, xb = a["log10_omega_reduced"].to_numpy(float), b["log10_omega_reduced"].to_numpy(float)
        rms, n = [], 0
        for c in CHANNELS:
            d = _overlap_difference(xa, a[c].to_numpy(float), xb, b[c].to_numpy(float))
            n = d.size
            rms.append(float(np.sqrt(np.mean(d**2))) if d.size else math.nan)
        rows.append(
            (la, lb, float(a["temperature_C"].mean()), float(b["temperature_C"].mean()), n, *rms)
        )
    return pd.DataFrame(
        rows,
        columns=[
            "segment_low",
            "segment_high",
            "T_low",
            "T_high",
            "n_overlap",
            "rms_log10_storage",
            "rms_log10_loss",
        ],
    )


def shifted(frame: pd.DataFrame, log10_aT: dict) -> pd.DataFrame:
    """Sweeps (``segment, temperature_C, omega_rad_s, storage_MPa, loss_MPa``) shifted by
    given factors (``{segment: log10 aT}``): omega_r = omega a(T)."""
    out = pd.DataFrame(
        {
            "segment": frame["segment"].astype(str),
            "temperature_C": frame["temperature_C"].astype(float),
            "log10_storage": np.log10(frame["storage_MPa"].to_numpy(float)),
            "log10_loss": np.log10(frame["loss_MPa"].to_numpy(float)),
        }
    )
    shift = out["segment"].map({str(k): float(v) for k, v in log10_aT.items()})
    if shift.isna().any():
        missing = sorted(set(out["segment"][shift.isna()]))
        raise KeyError(f"no shift factor for segments {missing}")
    out["log10_omega_reduced"] = np.log10(frame["omega_rad_s"].to_numpy(float)) + shift
    return out


def _master_spline(x, y, points_per_knot):
    # imported here: most jobs that import this module never fit a master spline
    from scipy.interpolate import LSQUnivariateSpline

    order = np.argsort(x)
    x, y = x[order], y[order]
    n_knots = max(0, min(x.size // points_per_knot, x.size - 5))
    knots = np.quantile(x, np.linspace(0, 1, n_knots + 2)[1:-1]) if n_knots else []
    knots = np.unique(np.asarray(knots))
    knots = knots[(knots > x[0]) & (knots < x[-1])]
    # a tiny jitter keeps tied abscissae (same reduced frequency in two sweeps) valid
    x = x + np.arange(x.size) * 1e-12
    return LSQUnivariateSpline(x, y, knots, k=3)


def isotherm_residuals(
    master: pd.DataFrame, points_per_knot: int = 8, x="log10_omega_reduced", channels=CHANNELS
) -> pd.DataFrame:
    """Each isotherm's RMS distance from the master curve (module docstring).

    ``x`` and ``channels`` name the abscissa and the curves (relaxation segments:
    ``log10_t_reduced`` and ``("log10_E",)``).

    Returns
    -------
    pandas.DataFrame
        ``segment, temperature_C``, ``rms_<channel>`` per channel (``rms_log10_storage``,
        ``rms_log10_loss``) and ``rms_log10`` (the channels pooled).
    """
    xs = master[x].to_numpy(float)
    splines = {c: _master_spline(xs, master[c].to_numpy(float), points_per_knot) for c in channels}
    rows = []
    for label, g in _by_temperature(master):
        xg = g[x].to_numpy(float)
        r = [g[c].to_numpy(float) - splines[c](xg) for c in channels]
        rms = [float(np.sqrt(np.mean(ri**2))) for ri in r]
        pooled = float(np.sqrt(np.mean(np.concatenate(r) ** 2)))
        rows.append((label, float(g["temperature_C"].mean()), *rms, pooled))
    names = [f"rms_{c}" for c in channels]
    return pd.DataFrame(rows, columns=["segment", "temperature_C", *names, "rms_log10"])


def van_gurp_palmen(frame: pd.DataFrame) -> pd.DataFrame:
    """``segment, temperature_C, log10_complex, phase_deg`` of each point (shift-free).

    ``frame`` has ``log10_storage, log10_loss`` or ``storage_MPa, loss_MPa``.
    """
    if "log10_storage" in frame:
        s, l_ = 10.0 ** frame["log10_storage"].to_numpy(float), 10.0 ** frame["log10_loss"]
    else:
        s, l_ = frame["storage_MPa"].to_numpy(float), frame["loss_MPa"]
    l_ = np.asarray(l_, dtype=float)
    return pd.DataFrame(
        {
            "segment": frame["segment"].astype(str).to_numpy(),
            "temperature_C": frame["temperature_C"].to_numpy(float),
            "log10_complex": 0.5 * np.log10(s * s + l_ * l_),
            "phase_deg": np.degrees(np.arctan2(l_, s)),
        }
    )


def vgp_mismatch(vgp: pd.DataFrame) -> pd.DataFrame:
    """RMS phase-angle difference (degrees) of neighbouring isotherms over common |E*|."""
    groups = _by_temperature(vgp)
    rows = []
    for (la, a), (lb, b) in zip(groups[:-1], groups[1:], strict=True):
        d = _overlap_difference(
            a["log10_complex"].to_numpy(float),
            a["phase_deg"].to_numpy(float),
            b["log10_complex"].to_numpy(float),
            b["phase_deg"].to_numpy(float),
        )
        rms = float(np.sqrt(np.mean(d**2))) if d.size else math.nan
        rows.append(
            (la, lb, float(a["temperature_C"].mean()), float(b["temperature_C"].mean()), rms)
        )
    return pd.DataFrame(rows, columns=["segment_low", "segment_high", "T_low", "T_high", "rms_deg"])


def noise_level(master: pd.DataFrame, channels=CHANNELS, points_per_knot: int = 8) -> float:
    """The noise of the shifted points (the given channels) about the master curve: the
    channels' :func:`scatter_noise` pooled."""
    x = master["log10_omega_reduced"].to_numpy(float)
    levels = [scatter_noise(x, master[c].to_numpy(float), points_per_knot) for c in channels]
    return float(np.sqrt(np.mean(np.square(levels))))


def scatter_noise(x, y, points_per_knot: int = 8) -> float:
    """sqrt(RSS / (n - p)) of the points about the master spline, p its coefficients: the
    spline absorbs p degrees of freedom of the noise (about 1 in ``points_per_knot``)."""
    x = np.asarray(x, float)
    spline = _master_spline(x, np.asarray(y, float), points_per_knot)
    r = np.asarray(y, float) - spline(x)
    p = spline.get_coeffs().size
    return float(np.sqrt(np.sum(r**2) / max(x.size - p, 1)))


def scatter(x, y, points_per_knot: int = 8) -> np.ndarray:
    """Residuals of points (x, y) about the model-free master spline through them all."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    return y - _master_spline(x, y, points_per_knot)(x)


def superposition_warning(residuals: pd.DataFrame, noise=None) -> str | None:
    """One line naming the isotherms that do not superpose and by how much, or None.

    ``noise``: optional ``{segment: noise}`` (decades, the two channels pooled); see the
    module docstring for the rule with and without it.
    """
    r = residuals["rms_log10"].to_numpy(float)
    if noise is not None:
        own = residuals["segment"].astype(str).map({str(k): float(v) for k, v in noise.items()})
        limits = np.maximum(NOISE_FACTOR * own.to_numpy(float), RESIDUAL_FLOOR_DECADES)
        rule = f"above {NOISE_FACTOR:g} x the sweep's own noise and {RESIDUAL_FLOOR_DECADES:g}"
    else:
        limit = max(OUTLIER_FACTOR * float(np.median(r)), RESIDUAL_FLOOR_DECADES)
        limits = np.full(r.size, limit)
        rule = f"above {limit:.3f}, {OUTLIER_FACTOR:g} x the median {np.median(r):.3f}"
    bad = residuals[r > limits]
    if bad.empty:
        return None
    named = ", ".join(
        f"{row.segment} ({row.temperature_C:.1f} degC): {row.rms_log10:.3f}"
        for row in bad.itertuples()
    )
    return (
        f"{len(bad)} of {len(residuals)} isotherms do not superpose (RMS log10 distance from "
        f"the master curve {rule} decades): {named}"
    )
