"""What every exported card states about its run, and how a shift law is classified.

The package convention (``smpvisco.identification.shift``): reduced time dt_r = dt / a(T),
log10 a(T) in decades, T in degC, a > 1 below the reference temperature. A law is any object
with ``log10a(T)``; it has a closed form an FE code may know when it is a
``ShiftFunction``-like object of kind ``wlf`` (C1, C2, T_ref), ``arrhenius`` (Ea in J/mol,
T_ref in degC) or ``polynomial`` (coefficients highest power first); anything else (a
piecewise or tabulated law) goes by the table route.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KELVIN_OFFSET = 273.15
GAS_CONSTANT = 8.314462618  # J / (mol K), as smpvisco.identification.shift
CLOSED_FORMS = ("wlf", "arrhenius", "polynomial")


def fmt(x) -> str:
    """A float with 17 significant digits: the card reproduces the law to rounding."""
    return f"{float(x):.17g}"


def law_kind(law) -> str:
    """``wlf``, ``arrhenius``, ``polynomial`` (closed forms) or ``table`` (any other law)."""
    kind = getattr(law, "kind", None)
    return kind if kind in CLOSED_FORMS else "table"


def law_formula(law) -> str:
    """The law in words and symbols, with its constants, units and sign convention."""
    kind = law_kind(law)
    if kind == "wlf":
        return (
            f"WLF: log10 a(T) = -C1 (T - T_ref) / (C2 + T - T_ref), C1 = {fmt(law.C1)}, "
            f"C2 = {fmt(law.C2)} degC, T_ref = {fmt(law.T_ref)} degC"
        )
    if kind == "arrhenius":
        return (
            "Arrhenius: ln a(T) = (Ea / R) (1 / T_K - 1 / T_ref,K), T_K = T + 273.15 K, "
            f"Ea = {fmt(law.Ea)} J/mol, R = {fmt(GAS_CONSTANT)} J/(mol K), "
            f"T_ref = {fmt(law.T_ref)} degC"
        )
    if kind == "polynomial":
        terms = " + ".join(
            f"({fmt(c)}) T^{len(law.coefficients) - 1 - k}" for k, c in enumerate(law.coefficients)
        )
        return f"polynomial: log10 a(T) = {terms}, T in degC"
    name = type(law).__name__
    return f"{name} (no closed form an FE code knows): tabulated log10 a(T), T in degC"


@dataclass(frozen=True)
class ExportContext:
    """The run an export comes from, for its comments and its table range.

    ``T_min``/``T_max``: the temperatures of the data the law was fitted to (degC);
    ``dataset``: the configured dataset name; ``card_route``: ``staircase`` or
    ``least_squares``; ``law_name``: the name of the selected fit in shift_fit.json;
    ``paper``: whether the run carries the paper's layer (only then is the paper cited).
    """

    T_min: float
    T_max: float
    dataset: str = "unnamed dataset"
    card_route: str = "unknown"
    law_name: str = ""
    paper: bool = False

    def __post_init__(self):
        if not (np.isfinite(self.T_min) and np.isfinite(self.T_max) and self.T_max > self.T_min):
            raise ValueError(f"need T_min < T_max, got {self.T_min!r}, {self.T_max!r}")

    def check_temperatures(self, n: int = 20) -> np.ndarray:
        """``n`` temperatures spread over the data's range, ends included (degC)."""
        return np.linspace(self.T_min, self.T_max, n)

    def header(self, series, prefix: str) -> list[str]:
        """Comment lines: source, data, card route, law, units and conventions."""
        cite = " (reproduction of Xiao, Guo & Nguyen 2015)" if self.paper else ""
        law = self.law_name or law_kind(series.shift)
        return [
            f"{prefix} Material card exported by smpvisco{cite}",
            f"{prefix} data: {self.dataset}, shift factors measured at "
            f"{fmt(self.T_min)} .. {fmt(self.T_max)} degC; card route: {self.card_route}; "
            f"N = {series.tau.size} Maxwell branches",
            f"{prefix} shift law selected: {law}; {law_formula(series.shift)}",
            f"{prefix} convention: reduced time dt_r = dt / a(T); a > 1 below T_ref (slower);",
            f"{prefix} Prony reference temperature T_ref = {fmt(series.T_ref)} degC; units "
            "MPa, s, degC",
        ]
