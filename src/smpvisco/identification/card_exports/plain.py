"""A plain card for Python FE codes: JSON (moduli, Prony terms, the law, its table) and CSV.

JSON keys: ``units``, ``conventions`` (sentences), ``source`` (data, card route, law),
``G_eq``, ``kappa``, ``G_0`` (MPa), ``prony`` (``tau_s``, ``G_MPa``, ``g`` = G_i / G_0),
``shift`` (``law``: the package's own dict where the law has one, ``formula``, and
``table``: T_C, log10_a, dlog10a_dT of the cubic-Hermite table with its ``max_error``), and
``check``: 20 temperatures over the data with the law's log10 a, to test a reader against.
The CSV is the table alone (T_C, log10_a, dlog10a_dT_per_C).
"""

from __future__ import annotations

import pandas as pd

from smpvisco.identification.card_exports.context import ExportContext, law_formula, law_kind
from smpvisco.identification.card_exports.table import tabulate


def plain_card(series, context: ExportContext) -> dict:
    """The JSON card of ``series`` (a PronySeries)."""
    law = series.shift
    table, error = tabulate(law, context.T_min, context.T_max)
    check = context.check_temperatures()
    G0 = series.G_instantaneous
    return {
        "units": {"modulus": "MPa", "time": "s", "temperature": "degC"},
        "conventions": [
            "reduced time dt_r = dt / a(T); at temperature T the relaxation times are tau_i a(T)",
            "log10_a in decades (base 10), T in degC; a > 1 below the reference temperature",
            "G(t) = G_eq + sum_i G_i exp(-t / tau_i); bulk response elastic (kappa)",
            "table: cubic Hermite between nodes from values and slopes; end values held outside",
        ],
        "source": {
            "header": [line.removeprefix("#").strip() for line in context.header(series, "#")],
            "dataset": context.dataset,
            "card_route": context.card_route,
            "law_selected": context.law_name or law_kind(law),
            "data_T_range_C": [context.T_min, context.T_max],
        },
        "T_ref_C": float(series.T_ref),
        "G_eq": float(series.G_eq),
        "G_0": G0,
        "kappa": float(series.kappa),
        "prony": {
            "tau_s": series.tau.tolist(),
            "G_MPa": series.G.tolist(),
            "g": (series.G / G0).tolist(),
        },
        "shift": {
            "kind": law_kind(law),
            "law": law.to_dict() if hasattr(law, "to_dict") else None,
            "formula": law_formula(law),
            "table": {
                "T_C": table.T.tolist(),
                "log10_a": table.value.tolist(),
                "dlog10a_dT_per_C": table.slope.tolist(),
                "max_error_decades": error,
            },
        },
        "check": {"T_C": check.tolist(), "log10_a": [float(v) for v in law.log10a(check)]},
    }


def shift_table_frame(series, context: ExportContext) -> pd.DataFrame:
    """The CSV table of the card's law."""
    table, _ = tabulate(series.shift, context.T_min, context.T_max)
    return pd.DataFrame({"T_C": table.T, "log10_a": table.value, "dlog10a_dT_per_C": table.slope})
