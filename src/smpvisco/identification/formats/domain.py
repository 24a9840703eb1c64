"""Wrong domain: relaxation data that look like frequency sweeps, and the reverse.

Relaxation data relax: a "time" column along which the modulus rises markedly, or that
runs over whole decades on a log grid as frequency sweeps do, is refused
(:func:`check_relaxation`), and a frequency sweep whose storage modulus falls with
frequency likewise (:func:`check_frequency`), with a message that says which way round the
data look, before any shifting is attempted.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError

# the formats read as relaxation segments (smpvisco.identification.dataset)
TIME_DOMAIN_FORMATS = ("segments", "long")
# the formats read as tables (smpvisco.identification.formats.by_format)
TABLE_FORMATS = ("master_curve", "frequency")


def _decade_grid(x) -> bool:
    """True for a log-uniform grid with a whole number of points per decade that starts and
    ends on decades (how frequency sweeps are programmed: 0.1, 0.1468, ... 100)."""
    x = np.sort(np.asarray(x, dtype=float))
    if x.size < 4 or np.any(x <= 0):
        return False
    lx = np.log10(x)
    steps = np.diff(lx)
    if not np.allclose(steps, steps.mean(), rtol=1e-3, atol=1e-6) or steps.mean() <= 0:
        return False
    per_decade = 1.0 / steps.mean()
    on_decades = all(abs(v - round(v)) < 1e-3 for v in (lx[0], lx[-1]))
    return abs(per_decade - round(per_decade)) < 1e-2 and on_decades


def _rise(log10_x, log10_y) -> tuple[float, float]:
    """Least-squares slope of log10 y on log10 x and its t statistic."""
    x, y = np.asarray(log10_x, dtype=float), np.asarray(log10_y, dtype=float)
    A = np.column_stack([np.ones_like(x), x - x.mean()])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = max(x.size - 2, 1)
    s2 = float(np.sum((y - A @ coef) ** 2)) / dof
    se = math.sqrt(s2 / max(float(np.sum((x - x.mean()) ** 2)), 1e-300))
    return float(coef[1]), float(coef[1] / se) if se > 0 else math.inf


def check_relaxation(source, time_s, modulus_MPa, label="") -> None:
    """Refuse relaxation data that look like a frequency sweep (module docstring).

    Parameters
    ----------
    source : str
        File named in the message.
    time_s, modulus_MPa : array_like
        One segment (or the master curve).
    label : str
        Segment named in the message.
    """
    t, E = np.asarray(time_s, dtype=float), np.asarray(modulus_MPa, dtype=float)
    if t.size < 4 or np.any(t <= 0) or np.any(E <= 0):
        return
    slope, tstat = _rise(np.log10(t), np.log10(E))
    rise = float(np.log10(E[np.argmax(t)]) - np.log10(E[np.argmin(t)]))
    where = f"segment {label!r}: " if label else ""
    if slope > 0 and tstat > 5.0 and rise > 0.01:
        grid = " and its times run over whole decades on a log grid" if _decade_grid(t) else ""
        raise InputError(
            source,
            f"{where}the modulus rises with 'time' (by {rise:.3g} decades){grid}: relaxation "
            "data relax. This looks like a frequency sweep with the frequency column read "
            "as time; set dataset.format: frequency (or fix the column mapping)",
            where="column 'time'",
        )


def check_frequency(source, omega, storage_MPa, label="") -> None:
    """Refuse a frequency sweep whose storage modulus falls with frequency.

    Parameters
    ----------
    source : str
        File named in the message.
    omega, storage_MPa : array_like
        One isothermal sweep.
    label : str
        Sweep named in the message.
    """
    w, E = np.asarray(omega, dtype=float), np.asarray(storage_MPa, dtype=float)
    if w.size < 4 or np.any(w <= 0) or np.any(E <= 0):
        return
    slope, tstat = _rise(np.log10(w), np.log10(E))
    fall = float(np.log10(E[np.argmin(w)]) - np.log10(E[np.argmax(w)]))
    if slope < 0 and tstat < -5.0 and fall > 0.01:
        where = f"sweep {label!r}: " if label else ""
        raise InputError(
            source,
            f"{where}the storage modulus falls with frequency (by {fall:.3g} decades): it "
            "rises in any viscoelastic solid. This looks like relaxation data (a time "
            "column read as frequency); use dataset.format: segments, long or master_curve",
            where="column 'frequency'",
        )


def frequency_frame(frame: pd.DataFrame) -> bool:
    """True when an ingested frame holds frequency-domain data (``omega_rad_s`` column)."""
    return "omega_rad_s" in frame.columns
