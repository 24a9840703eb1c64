"""Abaqus keywords: neo-Hooke + Prony + *TRS, with the shift law on the route Abaqus knows.

Data lines as in the Abaqus Keywords Reference: ``*HYPERELASTIC, NEO HOOKE`` "C10, D1";
``*VISCOELASTIC, TIME=PRONY`` one term per line "g_i, k_i, tau_i"; MODULI=INSTANTANEOUS
because C10 = G_0/2 and D1 = 2/kappa are instantaneous moduli (G_0 = G_eq + sum G_i,
g_i = G_i / G_0, bulk k_i = 0: the volumetric response is elastic).

The shift law: ``*TRS, DEFINITION=WLF`` (data T_ref, C1, C2; log10 a = -C1 (T - T_ref) /
(C2 + T - T_ref), the package's WLF); ``*TRS, DEFINITION=ARRHENIUS`` (data T_ref, E0, R;
ln a = (E0 / R) (1 / (T - T_Z) - 1 / (T_ref - T_Z)) with the absolute zero T_Z = -273.15
set by ``*PHYSICAL CONSTANTS``, the package's Arrhenius in degC); every other law
(the polynomial, a piecewise or tabulated law) ``*TRS, DEFINITION=USER`` with the UTRS of
:func:`smpvisco.identification.card_exports.fortran.utrs_source`.
"""

from __future__ import annotations

from smpvisco.identification.card_exports.context import (
    GAS_CONSTANT,
    KELVIN_OFFSET,
    ExportContext,
    fmt,
    law_kind,
)
from smpvisco.identification.card_exports.fortran import utrs_source
from smpvisco.identification.card_exports.table import tabulate


def trs_route(law) -> str:
    """``WLF``, ``ARRHENIUS`` or ``USER`` (the generated UTRS)."""
    kind = law_kind(law)
    return {"wlf": "WLF", "arrhenius": "ARRHENIUS"}.get(kind, "USER")


def abaqus_card(series, context: ExportContext, material_name: str = "SMP") -> str:
    """The ``.inp`` block of ``series`` (a PronySeries) with its *TRS."""
    law = series.shift
    route = trs_route(law)
    G0 = series.G_instantaneous
    lines = [
        *context.header(series, "**"),
        f"** G_eq = {fmt(series.G_eq)} MPa, G_0 = G_eq + sum G_i = {fmt(G0)} MPa, "
        f"kappa = {fmt(series.kappa)} MPa; bulk response elastic: k_i = 0",
        "** Abaqus integrates a hereditary integral on the deviatoric Kirchhoff stress;",
        "** smpvisco's own solver uses a finite-strain Maxwell flow rule (Reese-Govindjee):",
        "** both agree in the small-strain limit.",
        "** Temperatures in degC. TRS route: " + _route_note(law, route, context),
    ]
    if route == "ARRHENIUS":
        lines.append(f"*PHYSICAL CONSTANTS, ABSOLUTE ZERO={fmt(-KELVIN_OFFSET)}")
    lines += [
        f"*MATERIAL, NAME={material_name}",
        "*HYPERELASTIC, NEO HOOKE, MODULI=INSTANTANEOUS",
        f"{fmt(G0 / 2.0)}, {fmt(2.0 / series.kappa)}",
        "*VISCOELASTIC, TIME=PRONY",
    ]
    g = series.G / G0
    lines += [f"{fmt(gi)}, 0., {fmt(ti)}" for gi, ti in zip(g, series.tau, strict=True)]
    lines.append(f"*TRS, DEFINITION={route}")
    if route == "WLF":
        lines.append(f"{fmt(law.T_ref)}, {fmt(law.C1)}, {fmt(law.C2)}")
    elif route == "ARRHENIUS":
        lines.append(f"{fmt(law.T_ref)}, {fmt(law.Ea)}, {fmt(GAS_CONSTANT)}")
    return "\n".join(lines) + "\n"


def _route_note(law, route, context) -> str:
    if route == "WLF":
        return "DEFINITION=WLF (data: T_ref, C1, C2; log10 a, decades)."
    if route == "ARRHENIUS":
        return (
            "DEFINITION=ARRHENIUS (data: T_ref, E0 in J/mol, R in J/(mol K); ln a, "
            "absolute zero -273.15 degC by *PHYSICAL CONSTANTS)."
        )
    if law_kind(law) == "polynomial":
        return "DEFINITION=USER: compile abaqus_utrs.f (the polynomial, exact)."
    _, error = tabulate(law, context.T_min, context.T_max)
    return (
        "DEFINITION=USER: compile abaqus_utrs.f (cubic-Hermite table of log10 a, "
        f"interpolation error <= {error:.3e} decades)."
    )


def abaqus_utrs(series, context: ExportContext) -> str:
    """The UTRS source for the card's law (used by the card when its route is USER)."""
    header = [line.removeprefix("**").strip() for line in context.header(series, "**")]
    return utrs_source(series.shift, context.T_min, context.T_max, header)
