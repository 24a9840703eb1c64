"""ANSYS APDL: TB,HYPER NEO (mu, d) + TB,PRONY SHEAR (a_i, tau_i) + TB,SHIFT.

ANSYS's shift function A multiplies time (reduced time = integral of A dt), so A = 1 / a of
the package. ``TB,SHIFT,,,,WLF``: C1 = T_ref, C2 = the WLF C1, C3 = the WLF C2, with
log10 A = C2 (T - C1) / (C3 + T - C1) = -log10 a. ``TB,SHIFT,,,,TN`` (Tool-Narayanaswamy
without fictive temperature) for Arrhenius: C1 = T_ref, C2 = H / R = Ea / R in K, with
ln A = (H / R) (1 / T_ref - 1 / T) in absolute temperature, which ``TOFFST,273.15`` makes
of the model's degC. Every other law goes by ``TB,SHIFT,,,,USER``: its constants are the
cubic-Hermite table of log10 a (n, then n nodes in degC, n values, n slopes in decades/degC) for
a user shift routine to evaluate (SMPLOG10A in abaqus_utrs.f evaluates the same law: the
table itself, or the polynomial exactly).
TBDATA takes a starting location and at most 6 values per command.
"""

from __future__ import annotations

import numpy as np

from smpvisco.identification.card_exports.context import (
    GAS_CONSTANT,
    KELVIN_OFFSET,
    ExportContext,
    fmt,
    law_kind,
)
from smpvisco.identification.card_exports.table import tabulate


def _tbdata(values) -> list[str]:
    values = list(values)
    return [
        f"TBDATA,{start + 1}," + ",".join(fmt(v) for v in values[start : start + 6])
        for start in range(0, len(values), 6)
    ]


def shift_constants(law, context: ExportContext):
    """``(TBOPT, constants, note)`` of the TB,SHIFT table for ``law``."""
    kind = law_kind(law)
    if kind == "wlf":
        return "WLF", [law.T_ref, law.C1, law.C2], "WLF (C1 = T_ref, C2, C3 = WLF C1, C2)"
    if kind == "arrhenius":
        return "TN", [law.T_ref, law.Ea / GAS_CONSTANT], "TN (C1 = T_ref, C2 = Ea/R in K)"
    table, error = tabulate(law, context.T_min, context.T_max)
    values = [table.T.size, *table.T, *table.value, *table.slope]
    note = (
        f"USER: cubic-Hermite table of log10 a over {fmt(table.T[0])} .. "
        f"{fmt(table.T[-1])} degC, {table.T.size} nodes, interpolation error <= "
        f"{error:.3e} decades; end values held outside"
    )
    return "USER", values, note


def ansys_card(series, context: ExportContext, mat_id: int = 1) -> str:
    """The APDL block of ``series`` (a PronySeries) with its TB,SHIFT."""
    G0 = series.G_instantaneous
    n = series.tau.size
    tbopt, constants, note = shift_constants(series.shift, context)
    lines = [
        *context.header(series, "!"),
        f"! mu = G_0 = G_eq + sum G_i = {fmt(G0)} MPa (instantaneous), d = 2/kappa, "
        f"kappa = {fmt(series.kappa)} MPa",
        "! ANSYS's shift A multiplies time: A = 1/a, log10 A = -log10 a.",
        f"! TB,SHIFT route: {note}",
        f"TB,HYPER,{mat_id},,,NEO",
        f"TBDATA,1,{fmt(G0)},{fmt(2.0 / series.kappa)}",
        f"TB,PRONY,{mat_id},1,{n},SHEAR",
        *_tbdata(np.column_stack([series.G / G0, series.tau]).ravel()),
        f"! TB,PRONY,{mat_id},1,0,BULK omitted: the bulk response is purely elastic.",
    ]
    if tbopt == "TN":
        lines.append(f"TOFFST,{fmt(KELVIN_OFFSET)}")
    lines.append(f"TB,SHIFT,{mat_id},1,{len(constants)},{tbopt}")
    lines += _tbdata(constants)
    return "\n".join(lines) + "\n"
