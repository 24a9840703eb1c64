"""Shift functions for materials measured across their glass transition.

Two laws beside the polynomial, WLF and Arrhenius of
:mod:`smpvisco.identification.shift.function`, with the same interface (``kind``,
``log10a``, ``dlog10a_dT``, ``a``, ``to_dict``/``from_dict``); their fits are in
:mod:`smpvisco.identification.shift.laws_tg`.

- :class:`PiecewiseLaw`: Arrhenius below a transition temperature T_g, WLF above it, both
  written relative to T_g so that each is 0 there and the law is continuous in log a(T)::

      f(T) = Ea / (R ln 10) (1/T_K - 1/T_g,K)      T < T_g
      f(T) = -C1 (T - T_g) / (C2 + T - T_g)        T >= T_g
      log10 a(T) = f(T) - f(T_ref)

  With C2 > 0 the WLF branch has no singularity above T_g. The slope may jump at T_g (the
  kink of a thermoset's shift factors at its T_g); the value does not.
- :class:`MonotoneTableLaw`: tabulated factors (non-increasing in T) joined by a monotone
  cubic (PCHIP), linear beyond the table with the end slopes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

GAS_CONSTANT = 8.314462618  # J / (mol K), CODATA 2018 (exact since the 2019 SI)
KELVIN_OFFSET = 273.15
LN10 = math.log(10.0)


def _arrhenius_slope(Ea: float) -> float:
    return Ea / (GAS_CONSTANT * LN10)


@dataclass(frozen=True)
class PiecewiseLaw:
    """Arrhenius below ``T_g``, WLF above, continuous at ``T_g`` and 0 at ``T_ref`` (degC)."""

    T_g: float
    Ea: float  # J/mol, below T_g
    C1: float
    C2: float  # K, above T_g
    T_ref: float
    kind: str = field(default="piecewise", init=False)

    def __post_init__(self):
        values = (self.T_g, self.Ea, self.C1, self.C2, self.T_ref)
        if not np.all(np.isfinite(values)):
            raise ValueError("piecewise shift law needs finite T_g, Ea, C1, C2 and T_ref")
        if self.C2 <= 0 or self.T_g <= -KELVIN_OFFSET:
            raise ValueError("piecewise shift law needs C2 > 0 and T_g above 0 K")

    def _branches(self, T):
        T = np.asarray(T, dtype=float)
        if np.any(T + KELVIN_OFFSET <= 0):
            raise ValueError("piecewise shift evaluated at or below absolute zero")
        dT = T - self.T_g
        below = _arrhenius_slope(self.Ea) * (
            1.0 / (T + KELVIN_OFFSET) - 1.0 / (self.T_g + KELVIN_OFFSET)
        )
        above = -self.C1 * np.maximum(dT, 0.0) / (self.C2 + np.maximum(dT, 0.0))
        return T, np.where(dT < 0, below, above)

    def log10a(self, T):
        _, f = self._branches(T)
        return f - self._branches(self.T_ref)[1]

    def dlog10a_dT(self, T):
        T = np.asarray(T, dtype=float)
        below = -_arrhenius_slope(self.Ea) / (T + KELVIN_OFFSET) ** 2
        above = -self.C1 * self.C2 / (self.C2 + np.maximum(T - self.T_g, 0.0)) ** 2
        return np.where(T < self.T_g, below, above)

    def a(self, T):
        return 10.0 ** self.log10a(T)

    def to_dict(self) -> dict:
        return {
            "kind": "piecewise",
            "T_g": self.T_g,
            "Ea": self.Ea,
            "C1": self.C1,
            "C2": self.C2,
            "T_ref": self.T_ref,
        }

    @classmethod
    def from_dict(cls, d: dict) -> PiecewiseLaw:
        return cls(
            float(d["T_g"]), float(d["Ea"]), float(d["C1"]), float(d["C2"]), float(d["T_ref"])
        )


@dataclass(frozen=True, eq=False)
class MonotoneTableLaw:
    """Monotone cubic (PCHIP) through tabulated log10 a(T); linear outside the table."""

    temperature_C: tuple[float, ...]
    log10a_values: tuple[float, ...]
    T_ref: float
    kind: str = field(default="table", init=False)

    def __post_init__(self):
        T = np.asarray(self.temperature_C, dtype=float)
        y = np.asarray(self.log10a_values, dtype=float)
        if T.ndim != 1 or T.shape != y.shape or T.size < 2:
            raise ValueError("a shift table needs at least two temperatures and factors")
        if not (np.all(np.isfinite(T)) and np.all(np.isfinite(y)) and np.all(np.diff(T) > 0)):
            raise ValueError("a shift table needs finite factors at increasing temperatures")
        if np.any(np.diff(y) > 0):
            raise ValueError("a shift table must be non-increasing in temperature")
        # imported here: every card's shift function comes through this module, and only a
        # table law needs scipy (a job that never builds one does not load it)
        from scipy.interpolate import PchipInterpolator

        interpolant = PchipInterpolator(T, y, extrapolate=False)
        object.__setattr__(self, "_spline", interpolant)
        object.__setattr__(self, "_ends", (T[0], T[-1]))
        slopes = interpolant.derivative()(np.array([T[0], T[-1]]))
        object.__setattr__(self, "_end_slopes", tuple(float(s) for s in slopes))
        object.__setattr__(self, "_offset", 0.0)
        object.__setattr__(self, "_offset", float(self._raw(self.T_ref)))

    def _raw(self, T):
        T = np.asarray(T, dtype=float)
        lo, hi = self._ends
        inside = np.clip(T, lo, hi)
        value = self._spline(inside)
        value = value + np.where(T < lo, (T - lo) * self._end_slopes[0], 0.0)
        return value + np.where(T > hi, (T - hi) * self._end_slopes[1], 0.0)

    def log10a(self, T):
        return self._raw(T) - self._offset

    def dlog10a_dT(self, T):
        T = np.asarray(T, dtype=float)
        lo, hi = self._ends
        slope = self._spline.derivative()(np.clip(T, lo, hi))
        return np.where(T < lo, self._end_slopes[0], np.where(T > hi, self._end_slopes[1], slope))

    def a(self, T):
        return 10.0 ** self.log10a(T)

    def to_dict(self) -> dict:
        return {
            "kind": "table",
            "temperature_C": list(self.temperature_C),
            "log10a": list(self.log10a_values),
            "T_ref": self.T_ref,
        }

    @classmethod
    def from_dict(cls, d: dict) -> MonotoneTableLaw:
        return cls(
            tuple(float(t) for t in d["temperature_C"]),
            tuple(float(v) for v in d["log10a"]),
            float(d["T_ref"]),
        )


LAW_CLASSES = {"piecewise": PiecewiseLaw, "table": MonotoneTableLaw}
