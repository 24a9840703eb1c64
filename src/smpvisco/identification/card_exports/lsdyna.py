"""LS-DYNA *MAT_GENERAL_VISCOELASTIC (MAT_076), free format (comma-separated).

G(t) = sum_i G_i exp(-BETA_i t) with the equilibrium modulus as a term with BETA = 0,
BETA_i = 1/tau_i, BULK = kappa (elastic, no bulk relaxation). The shift: LS-DYNA scales time
by PHI(T) (t' = integral of PHI dt, so PHI = 1/a) with, on the card after the terms,
TREF, A, B: WLF PHI = exp(-A (T - TREF) / (B + T - TREF)) and, with B = 0, Arrhenius
PHI = exp(-A (1/T - 1/TREF)) in absolute temperature. Mapping of the package's laws:
WLF A = -C1 ln 10 (PHI grows above TREF), B = C2; Arrhenius A = Ea/R, TREF in K (the
model's temperatures then in K). Any other law has no MAT_076 form: the card carries the
WLF fitted to log10 a(T) over the data's range (least squares on 200 points), and states
its largest deviation from the law (minimax-like: the least-squares fit whose largest
deviation is smallest); the exact law goes with the JSON card.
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


def nearest_wlf(law, T_min: float, T_max: float):
    """``(T_ref, C1, C2, max_error_decades)``: the WLF closest to ``law`` on the range.

    A WLF law is log10 a = -C1 + C1 C2 / (T - T_inf) with T_inf = T_ref - C2: linear in
    (-C1, C1 C2) once T_inf is chosen. So T_inf is searched below T_min (a grid of 400
    gaps from 0.5 to 2000 degC, log-spaced, then refined around the best by a bounded
    scalar search), with linear least squares in decades on 200 points for the rest: no
    starting guess, no local minimum of the nonlinear problem.
    """
    T = np.linspace(T_min, T_max, 200)
    y = np.asarray(law.log10a(T), dtype=float)

    def solve(log_gap):
        x = 1.0 / (T - (T_min - np.exp(log_gap)))
        design = np.column_stack([np.ones_like(T), x])
        coef, *_ = np.linalg.lstsq(design, y, rcond=None)
        return coef, np.max(np.abs(design @ coef - y))

    grid = np.linspace(np.log(0.5), np.log(2000.0), 400)
    errors = [solve(g)[1] for g in grid]
    k = int(np.argmin(errors))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    # imported here: the card jobs import the exporters, only this fit needs scipy.optimize
    from scipy.optimize import minimize_scalar

    best = minimize_scalar(lambda g: solve(g)[1], bounds=(lo, hi), method="bounded").x
    best = best if solve(best)[1] <= errors[k] else grid[k]
    (A, B), err = solve(best)
    T_inf = T_min - np.exp(best)
    C1 = -A
    C2 = B / C1
    return float(T_inf + C2), float(C1), float(C2), float(err)


def shift_fields(law, context: ExportContext):
    """``(TREF, A, B, note)`` of the card's shift for ``law``."""
    kind = law_kind(law)
    if kind == "wlf":
        A, B, T_ref = -law.C1 * np.log(10.0), law.C2, law.T_ref
        return T_ref, A, B, "WLF, exact (A = -C1 ln 10, B = C2, TREF in degC)"
    if kind == "arrhenius":
        TREF = law.T_ref + KELVIN_OFFSET
        return TREF, law.Ea / GAS_CONSTANT, 0.0, "Arrhenius, exact (A = Ea/R; TREF and T in K)"
    T_ref, C1, C2, err = nearest_wlf(law, context.T_min, context.T_max)
    note = (
        f"WLF fitted to the {law_kind(law)} law over {fmt(context.T_min)} .. "
        f"{fmt(context.T_max)} degC (C1 = {fmt(C1)}, C2 = {fmt(C2)}): largest deviation "
        f"{err:.3g} decades of a(T) (MAT_076 has no other form; the exact law is in the "
        "JSON card)"
    )
    return T_ref, -C1 * np.log(10.0), C2, note


def lsdyna_card(series, context: ExportContext, mid: int = 1, density: float = 1e-9) -> str:
    """The keyword block of ``series`` (a PronySeries). ``density`` (t/mm^3 in the
    mm-t-s-N-MPa system; 1e-9 = 1000 kg/m^3) is not identified from DMA: set your own."""
    TREF, A, B, note = shift_fields(series.shift, context)
    rows = [(series.G_eq, 0.0), *zip(series.G, 1.0 / series.tau, strict=True)]
    lines = [
        "*KEYWORD",
        *context.header(series, "$"),
        "$ units mm, t, s, N, MPa; RO is a placeholder (not identified from DMA).",
        "$ LS-DYNA scales time by PHI = 1/a; shift: " + note,
        "*MAT_GENERAL_VISCOELASTIC",
        "$ MID, RO, BULK, PCF, EO, VO",
        f"{mid},{fmt(density)},{fmt(series.kappa)},0,0,0",
        "$ LCID, NT, BSTART, TRAMP, LCIDK, NTK, BSTARTK, TRAMPK",
        "0,0,0,0,0,0,0,0",
        f"$ GI (MPa), BETAI (1/s), KI, BETAKI: {len(rows)} term cards, the first G_eq "
        "(BETA = 0); check that your release reads this many",
        *(f"{fmt(G)},{fmt(beta)},0,0" for G, beta in rows),
        "$ TREF, A, B",
        f"{fmt(TREF)},{fmt(A)},{fmt(B)}",
        "*END",
    ]
    return "\n".join(lines) + "\n"
