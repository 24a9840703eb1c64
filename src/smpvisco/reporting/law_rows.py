"""Rows of the report's Fig. 2 table: every fitted shift law with its parameters.

Read from ``shift_fit.json`` (not from the paper layer), so they show for every material:
each law's parameters, RMS and AICc, the selected law marked, and a degenerate fit named as
such (it is no result and stays out of ``best``).
"""

from __future__ import annotations

from smpvisco.reporting.report_inputs import fmt


def law_parameters(function: dict | None) -> str:
    """One law's parameters as text (``shift_fit.json``'s form of each law)."""
    if not function:
        return "not fitted"
    kind = function.get("kind")
    if kind == "polynomial":
        coefficients = function["coefficients"][::-1]  # c0 first
        return ", ".join(f"c{k} = {fmt(c)}" for k, c in enumerate(coefficients))
    if kind == "table":
        return f"table of {len(function['temperature_C'])} factors (monotone cubic between them)"
    names = {"Ea": "Ea [J/mol]", "C1": "C1", "C2": "C2 [K]", "T_g": "T_g [degC]"}
    return ", ".join(f"{label} = {fmt(function[k])}" for k, label in names.items() if k in function)


def law_parameter_rows(shift_fit: dict) -> list[dict]:
    """Every fitted law's parameters, RMS and AICc (module docstring)."""
    fits = shift_fit.get("fits") or {}
    degenerate = (shift_fit.get("selection") or {}).get("degenerate") or {}
    rows = []
    for law, summary in fits.items():
        if summary is None:
            note = "not fitted"
        else:
            note = f"rms {fmt(summary.get('rms_log10a'))} decades, AICc {fmt(summary.get('aicc'))}"
        if law == shift_fit.get("selected"):
            note += "; selected"
        if law in degenerate:
            note += f"; {degenerate[law]} (not a result: left out of best)"
        rows.append(
            {
                "quantity": f"{law} law parameters",
                "paper": None,
                "ours": law_parameters(shift_fit.get(law)),
                "note": note,
            }
        )
    return rows
