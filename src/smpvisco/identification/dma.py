"""DMA temperature-sweep prediction of the linearised model (paper eq. 11) and its metrics.

    E'(w, T)  = E_eq + sum_i E_i x_i^2 / (1 + x_i^2),    x_i = w tau_i a(T)
    E''(w, T) = sum_i E_i x_i / (1 + x_i^2)                                     (eq. 11)
    tan d = E'' / E'

x_i spans ~1e-20..1e+20 over a sweep, so the terms are evaluated from ln x_i as
expit(2 ln x) and 1 / (2 cosh ln x): no overflow, no cancellation.

Cell averaging (``cell_average=True``): with log-uniform tau_i the discrete spectrum makes
E', E'' ripple with period Delta = log10(tau_i / tau_{i+1}) in log10 a(T) (one term per
decade: a few degC), an artefact of N, not of the material. Averaging eq. 11 over one
period of log10 a (16-point midpoint rule, exact for the periodic ripple's low harmonics)
is the same as spreading each E_i uniformly over its cell [log10 tau_i - Delta/2,
log10 tau_i + Delta/2], i.e. reading the staircase as a continuous spectrum. Transition
metrics are meant to be read on that sweep; the raw sweep is what eq. 11 literally gives,
and its ripple bumps (up to ~10 % of tan d for one term per decade) defeat any peak rule.

Transition metrics (``transition_metrics``), definitions fixed in advance, not tuned:
- peak: the lowest-temperature local maximum of tan d whose prominence is at least
  ``min_prominence`` (0.02) of the range of tan d over the sweep, i.e. the first distinct
  loss peak met on heating from the glass (a flow process can make tan d rise higher at the
  top of the sweep; measurement noise makes bumps smaller than that), refined by the
  vertex of the parabola through it and its two neighbours; if there is none, the largest
  value (``peak_at_sweep_edge`` says so);
- valley: the lowest tan d between the peak and the first higher temperature where tan d
  is back at the peak height (or the sweep end), if it lies inside that interval and tan d
  rises after it by at least the same prominence threshold;
- glassy baseline: the smallest tan d at temperatures below the peak;
- onset / end (primary, ``fraction`` = 0.1): where tan d rises above / falls back below
  baseline + fraction * (peak - baseline), i.e. where the glass-transition loss peak stands
  out of the glassy background by a tenth of its height, linearly interpolated. On the
  high side only the descent before the valley belongs to this peak: if tan d does not
  fall to the level before the valley, the end is the valley temperature, where the next
  process takes over (``end_rule`` says which applied);
- the same crossings at half height (``secondary_fraction`` = 0.5) are reported as the
  full width at half maximum, a second, narrower measure of the same peak.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.special import expit

from smpvisco.core.errors import InputError

LN10 = np.log(10.0)


def dynamic_moduli(series, omega, T, cell_average=False, samples=16):
    """(E', E'', tan d) by eq. 11 at angular frequency ``omega`` (rad/s), temperatures ``T``.

    ``omega`` and ``T`` broadcast against each other; the results have their common shape.
    ``cell_average``: average over one tau spacing of log10 a(T) (module docstring).
    """
    omega = np.asarray(omega, dtype=float)
    log10a = np.asarray(series.shift.log10a(T), dtype=float)
    omega, log10a = np.broadcast_arrays(omega, log10a)
    offsets = np.zeros(1)
    if cell_average:
        spacing = float(np.median(-np.diff(np.log10(series.tau))))
        offsets = spacing * ((np.arange(samples) + 0.5) / samples - 0.5)
    ln_x = (
        (np.log(omega) + LN10 * log10a)[..., None, None]
        + LN10 * offsets[:, None]
        + np.log(series.tau)
    )
    E_storage = series.E_eq + (expit(2.0 * ln_x) @ series.E).mean(axis=-1)
    E_loss = ((0.5 / np.cosh(np.clip(ln_x, -700.0, 700.0))) @ series.E).mean(axis=-1)
    return E_storage, E_loss, E_loss / E_storage


def temperature_grid(T_min: float, T_max: float, dT: float) -> np.ndarray:
    """T_min, T_min + dT, ..., T_max inclusive (T_max - T_min must be a multiple of dT)."""
    if not (T_max > T_min and dT > 0):
        raise ValueError(f"need T_max > T_min and dT > 0, got {T_min}, {T_max}, {dT}")
    n = int(round((T_max - T_min) / dT))
    if not np.isclose(T_min + n * dT, T_max, rtol=0, atol=1e-9 * max(1.0, abs(T_max))):
        raise ValueError(f"T_max - T_min = {T_max - T_min} is not a multiple of dT = {dT}")
    return np.linspace(T_min, T_max, n + 1)


def sweep(
    series, frequency_hz: float, T_min: float, T_max: float, dT: float, cell_average=False
) -> pd.DataFrame:
    """The predicted temperature sweep at one frequency (paper: 1 Hz, 40..172 degC)."""
    T = temperature_grid(T_min, T_max, dT)
    E1, E2, tan = dynamic_moduli(series, 2.0 * np.pi * frequency_hz, T, cell_average)
    return pd.DataFrame({"temperature_C": T, "storage_MPa": E1, "loss_MPa": E2, "tan_delta": tan})


# --- metrics -----------------------------------------------------------------------------


def _parabola_vertex(x, y, k):
    """Vertex of the parabola through points k-1, k, k+1 (falls back to point k)."""
    if k <= 0 or k >= x.size - 1:
        return float(x[k]), float(y[k])
    c2, c1, c0 = np.polyfit(x[k - 1 : k + 2] - x[k], y[k - 1 : k + 2], 2)
    if c2 == 0:
        return float(x[k]), float(y[k])
    dx = -c1 / (2.0 * c2)
    if abs(dx) > max(x[k + 1] - x[k], x[k] - x[k - 1]):
        return float(x[k]), float(y[k])
    return float(x[k] + dx), float(c0 + c1 * dx + c2 * dx * dx)


def _crossing(x, y, level, start, step):
    """First x where y drops below ``level`` walking from index ``start`` by ``step``."""
    j = start
    while 0 <= j + step < x.size:
        if y[j + step] < level <= y[j]:
            a, b = j, j + step
            return float(x[a] + (level - y[a]) * (x[b] - x[a]) / (y[b] - y[a]))
        j += step
    return float("nan")


def _sorted_columns(frame, columns, source):
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise InputError(source, "missing column", where=missing[0])
    frame = frame.sort_values("temperature_C")
    out = [frame[c].to_numpy(dtype=float) for c in columns]
    for c, v in zip(columns, out, strict=True):
        bad = ~np.isfinite(v)
        if bad.any():
            raise InputError(
                source, "non-finite value", where=f"column {c}, row {int(np.flatnonzero(bad)[0])}"
            )
    return out


def _glass_transition_peak(T, tan, min_prominence):
    """Index of the first distinct local maximum (module docstring), and whether it is one."""
    from scipy.signal import find_peaks

    peaks, _ = find_peaks(tan, prominence=min_prominence * np.ptp(tan))
    distinct = peaks
    if distinct.size:
        return int(distinct[0]), True
    return int(np.argmax(tan)), False


def tan_delta_peak(frame, min_prominence=0.02, source="sweep") -> tuple[float, float]:
    """(temperature, height) of the glass-transition tan d peak, parabola refined."""
    T, tan = _sorted_columns(frame, ["temperature_C", "tan_delta"], source)
    k, _ = _glass_transition_peak(T, tan, min_prominence)
    return _parabola_vertex(T, tan, k)


def transition_metrics(
    frame, fraction=0.1, secondary_fraction=0.5, min_prominence=0.02, source="sweep"
) -> dict:
    """Peak, valley, onset/end and half-height width of tan d (definitions: module docstring)."""
    T, tan = _sorted_columns(frame, ["temperature_C", "tan_delta"], source)
    if T.size < 5:
        raise InputError(source, f"{T.size} temperatures, at least 5 needed")
    k, distinct = _glass_transition_peak(T, tan, min_prominence)
    T_peak, tan_peak = _parabola_vertex(T, tan, k)
    back_up = np.flatnonzero(tan[k + 1 :] >= tan[k])
    stop = k + 1 + int(back_up[0]) if back_up.size else T.size
    has_valley = stop > k + 1
    if has_valley:
        v = k + 1 + int(np.argmin(tan[k + 1 : stop]))
        has_valley = v < T.size - 1 and tan[v + 1 :].max() - tan[v] >= min_prominence * np.ptp(tan)
    if has_valley:
        T_valley, tan_valley = _parabola_vertex(T, tan, v)
    else:
        v, T_valley, tan_valley = T.size - 1, float("nan"), float("nan")
    baseline = float(tan[: k + 1].min())
    result = {
        "tan_delta_peak_C": T_peak,
        "tan_delta_peak": tan_peak,
        "peak_at_sweep_edge": not distinct,
        "tan_delta_valley_C": T_valley,
        "tan_delta_valley": tan_valley,
        "glassy_baseline_tan_delta": baseline,
        "fraction": float(fraction),
    }
    for name, f in (("", fraction), ("half_height_", secondary_fraction)):
        level = baseline + f * (tan_peak - baseline)
        onset = _crossing(T, tan, level, k, -1)
        end = _crossing(T[: v + 1], tan[: v + 1], level, k, +1)
        end_rule = "crossing"
        if not np.isfinite(end) and has_valley and tan_valley >= level:
            end, end_rule = T_valley, "valley"
        result[f"{name}onset_C"] = onset
        result[f"{name}end_C"] = end
        result[f"{name}span_C"] = end - onset
        result[f"{name}end_rule"] = end_rule if np.isfinite(end) else "none"
    return result


def compare_to_measured(pred_frame, measured_frame, T_range=None, source="measured sweep"):
    """Relative error of the predicted E' at the measured temperatures; both tan d peaks.

    The prediction is interpolated linearly onto the measured temperatures inside
    ``T_range`` (default: the overlap of both sweeps). The measured tan d peak uses the same
    parabola-refined routine as the prediction.
    """
    T_p, E_p = _sorted_columns(pred_frame, ["temperature_C", "storage_MPa"], "predicted sweep")
    T_m, E_m = _sorted_columns(measured_frame, ["temperature_C", "storage_MPa"], source)
    lo, hi = (max(T_p[0], T_m[0]), min(T_p[-1], T_m[-1])) if T_range is None else T_range
    inside = (T_m >= lo) & (T_m <= hi) & (T_m >= T_p[0]) & (T_m <= T_p[-1])
    if inside.sum() < 2:
        raise InputError(
            source,
            f"fewer than 2 measured temperatures in [{lo}, {hi}] degC inside the predicted sweep",
        )
    if np.any(E_m[inside] <= 0):
        raise InputError(source, "storage modulus must be positive", where="storage_MPa")
    rel = np.interp(T_m[inside], T_p, E_p) / E_m[inside] - 1.0
    out = {
        "T_range_C": [float(lo), float(hi)],
        "n_points": int(inside.sum()),
        "storage_max_rel_error": float(np.max(np.abs(rel))),
        "storage_rms_rel_error": float(np.sqrt(np.mean(rel**2))),
        "predicted_tan_delta_peak_C": tan_delta_peak(pred_frame, source="predicted sweep")[0]
        if "tan_delta" in pred_frame.columns
        else float("nan"),
        "measured_tan_delta_peak_C": float("nan"),
    }
    if "tan_delta" in measured_frame.columns:
        out["measured_tan_delta_peak_C"] = tan_delta_peak(measured_frame, source=source)[0]
    return out


def temperature_range(dma: dict, temperatures) -> tuple[float, float]:
    """(T_min, T_max) of the DMA sweep prediction: the config's, or the data's span.

    Parameters
    ----------
    dma : dict
        The ``dma`` config section; ``T_min`` / ``T_max`` null take the data's span (the
        measured segment or sweep temperatures), rounded inwards to the ``dT`` grid (a
        multiple of dT from a multiple of dT, so the sweep grid fits it exactly).
    temperatures : array_like
        Temperatures of the shift factors (degC).

    Returns
    -------
    (float, float)
    """
    T = np.asarray(temperatures, dtype=float)
    dT = float(dma.get("dT") or 0.5)
    lo = float(np.ceil(T.min() / dT - 1e-9) * dT) if dma.get("T_min") is None else dma["T_min"]
    lo = float(lo)
    if dma.get("T_max") is not None:
        hi = float(dma["T_max"])
    else:
        hi = lo + float(np.floor((T.max() - lo) / dT + 1e-9) * dT)
    if not hi > lo:
        raise InputError(
            "dma options",
            f"no temperature range ({lo:g}..{hi:g} degC): a master curve without shift "
            "factors holds at T_ref only; give dma.T_min and dma.T_max or the shift factors",
            "T_min",
        )
    return lo, hi
