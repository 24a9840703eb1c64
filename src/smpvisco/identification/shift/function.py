"""Time-temperature shift functions log10 a(T).

The convention throughout the package: reduced time t_r = t / a(T), so a relaxation
time tau_ref at the reference temperature becomes tau_ref * a(T) at temperature T.
a(T) > 1 below the reference temperature (slower), < 1 above.

Three forms are supported, all serialisable to plain dicts (the Prony material card
carries one):

- ``polynomial``: log10 a(T) = sum_k c_k T^k with T in degC and coefficients given
  highest power first (the paper's eq. 10 form: c3, c2, c1, c0);
- ``wlf``: log10 a(T) = -C1 (T - T_ref) / (C2 + T - T_ref).  Below T_ref - C2 the
  WLF form is singular; ``log10a`` raises there rather than return nonsense.
- ``arrhenius``: log10 a(T) = Ea / (R ln 10) (1 / T - 1 / T_ref) with T and T_ref in
  kelvin (degC + 273.15 inside) and the activation energy ``Ea`` in J/mol; defined for
  T above absolute zero.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

# the physical constants live with the laws across T_g, which this module's from_dict reads
from smpvisco.identification.shift.function_tg import (  # noqa: E402
    GAS_CONSTANT,
    KELVIN_OFFSET,
    LAW_CLASSES,
)

KINDS = ("polynomial", "wlf", "arrhenius")


@dataclass(frozen=True)
class ShiftFunction:
    kind: str
    coefficients: tuple[float, ...] = field(default_factory=tuple)
    C1: float = float("nan")
    C2: float = float("nan")
    T_ref: float = float("nan")
    Ea: float = float("nan")  # J/mol, arrhenius only

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown shift function kind {self.kind!r}")
        if self.kind == "polynomial" and len(self.coefficients) == 0:
            raise ValueError("polynomial shift function needs coefficients")
        if self.kind == "wlf" and not np.all(np.isfinite([self.C1, self.C2, self.T_ref])):
            raise ValueError("WLF shift function needs finite C1, C2 and T_ref")
        if self.kind == "arrhenius" and not (
            np.all(np.isfinite([self.Ea, self.T_ref])) and self.T_ref > -KELVIN_OFFSET
        ):
            raise ValueError("Arrhenius shift function needs a finite Ea and T_ref above 0 K")

    @classmethod
    def polynomial(cls, coefficients) -> ShiftFunction:
        return cls("polynomial", tuple(float(c) for c in coefficients))

    @classmethod
    def wlf(cls, C1: float, C2: float, T_ref: float) -> ShiftFunction:
        return cls("wlf", C1=float(C1), C2=float(C2), T_ref=float(T_ref))

    @classmethod
    def arrhenius(cls, Ea: float, T_ref: float) -> ShiftFunction:
        """log10 a = Ea / (R ln 10) (1/T - 1/T_ref); ``Ea`` in J/mol, ``T_ref`` in degC."""
        return cls("arrhenius", Ea=float(Ea), T_ref=float(T_ref))

    def _kelvin(self, T) -> np.ndarray:
        T_K = np.asarray(T, dtype=float) + KELVIN_OFFSET
        if np.any(T_K <= 0):
            raise ValueError("Arrhenius shift evaluated at or below absolute zero")
        return T_K

    def log10a(self, T):
        T = np.asarray(T, dtype=float)
        if self.kind == "polynomial":
            return np.polyval(self.coefficients, T)
        if self.kind == "arrhenius":
            slope = self.Ea / (GAS_CONSTANT * np.log(10.0))
            return slope * (1.0 / self._kelvin(T) - 1.0 / (self.T_ref + KELVIN_OFFSET))
        dT = T - self.T_ref
        denom = self.C2 + dT
        if np.any(denom <= 0):
            raise ValueError(
                "WLF shift evaluated at or below its singularity "
                f"T = {self.T_ref - self.C2:.3g} degC"
            )
        return -self.C1 * dT / denom

    def dlog10a_dT(self, T):
        T = np.asarray(T, dtype=float)
        if self.kind == "polynomial":
            return np.polyval(np.polyder(self.coefficients), T)
        if self.kind == "arrhenius":
            return -self.Ea / (GAS_CONSTANT * np.log(10.0)) / self._kelvin(T) ** 2
        denom = self.C2 + T - self.T_ref
        return -self.C1 * self.C2 / denom**2

    def a(self, T):
        return 10.0 ** self.log10a(T)

    def to_dict(self) -> dict:
        if self.kind == "polynomial":
            return {"kind": "polynomial", "coefficients": list(self.coefficients)}
        if self.kind == "arrhenius":
            return {"kind": "arrhenius", "Ea": self.Ea, "T_ref": self.T_ref}
        return {"kind": "wlf", "C1": self.C1, "C2": self.C2, "T_ref": self.T_ref}

    @classmethod
    def from_dict(cls, d: dict) -> ShiftFunction:
        kind = d.get("kind")
        if kind == "polynomial":
            return cls.polynomial(d["coefficients"])
        if kind == "wlf":
            return cls.wlf(d["C1"], d["C2"], d["T_ref"])
        if kind == "arrhenius":
            return cls.arrhenius(d["Ea"], d["T_ref"])
        if kind in LAW_CLASSES:  # the laws across T_g: same interface, their own classes
            return LAW_CLASSES[kind].from_dict(d)
        raise ValueError(f"unknown shift function kind {kind!r}")


@lru_cache(maxsize=8)
def _gauss_legendre(n: int):
    # the nodes are an eigenvalue problem: computed once per n, not once per strip step
    x, w = np.polynomial.legendre.leggauss(n)
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def reduced_time_increment(
    shift: ShiftFunction | None,
    T0: float,
    T1: float,
    dt: float,
    gauss_points: int = 6,
    max_log10a_per_subinterval: float = 0.25,
) -> float:
    """integral of dt / a(T(t)) over a step of length dt with T linear from T0 to T1.

    a(T) can change by many decades within one cooling step, so the step is cut into
    sub-intervals over which log10 a changes by at most ``max_log10a_per_subinterval``
    (the mid-point is probed too: a cubic may turn inside the step), each integrated by
    Gauss-Legendre. ``shift=None`` means no temperature dependence (a = 1).
    """
    if dt <= 0:
        return 0.0
    if shift is None:
        return float(dt)
    l0, l1 = float(shift.log10a(T0)), float(shift.log10a(T1))
    if T0 == T1:
        return float(dt * 10.0 ** (-l0))
    lm = float(shift.log10a(0.5 * (T0 + T1)))
    spread = max(abs(l1 - l0), abs(lm - l0))
    n_sub = max(1, int(np.ceil(spread / max_log10a_per_subinterval)))
    x, w = _gauss_legendre(int(gauss_points))
    edges = np.linspace(0.0, 1.0, n_sub + 1)
    half = 0.5 * np.diff(edges)[:, None]
    s = (0.5 * (edges[:-1, None] + edges[1:, None]) + half * x).ravel()
    T = T0 + (T1 - T0) * s
    return float(dt * np.sum((half * w).ravel() * 10.0 ** (-shift.log10a(T))))
