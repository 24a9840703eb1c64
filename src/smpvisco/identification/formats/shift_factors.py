"""Given shift factors (``dataset.shift_factors``), the ones a master curve was built with.

Columns ``temperature`` and ``log10_aT``, or ``aT``; an optional ``log10_aT_std``. The
shift functions are fitted to them (:mod:`smpvisco.identification.shift.given`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.role_table import (
    check_positive,
    numeric,
    read_table,
    required_column,
)

SHIFT_NAMES = {
    "log10_aT": ("log10_at", "log10 at", "log10 a_t", "log a_t", "log at", "log(at)", "log10(at)"),
    "aT": ("at", "a_t", "a(t)", "shift factor"),
    "log10_aT_std": ("log10_at_std", "std", "log10 at std"),
}


def read_shift_factors(path, columns: Mapping | None = None, units: Mapping | None = None):
    """Shift factors of a master curve: ``temperature_C, log10_aT, log10_aT_std``.

    Parameters
    ----------
    path : str or Path
        CSV or spreadsheet with ``temperature`` and ``log10_aT`` (or ``aT``) columns.
    columns, units : mapping, optional
        ``dataset.columns`` / ``dataset.units`` (for the temperature column).

    Returns
    -------
    pandas.DataFrame
        Sorted by temperature; ``log10_aT_std`` NaN where not given.
    """
    table = read_table(path)
    temperature = required_column(table, "temperature", columns)
    T = numeric(table, temperature, "temperature", units)

    def first(role):
        return next((n for n in SHIFT_NAMES[role] if n in table.columns), None)

    log_name, a_name, std_name = first("log10_aT"), first("aT"), first("log10_aT_std")
    if log_name is not None:
        log10a = numeric(table, log_name, "log10_aT")
    elif a_name is not None:
        a = numeric(table, a_name, "aT")
        check_positive(table, a_name, a)
        log10a = np.log10(a)
    else:
        raise InputError(path, f"no log10_aT or aT column (columns: {sorted(table.columns)})")
    std = numeric(table, std_name, "std") if std_name else np.full(T.size, np.nan)
    if T.size < 2 or np.unique(T).size != T.size:
        raise InputError(path, "need at least two shift factors at distinct temperatures")
    order = np.argsort(T)
    return pd.DataFrame(
        {
            "segment": [f"T{k + 1}" for k in range(T.size)],
            "temperature_C": T[order],
            "log10_aT": log10a[order],
            "log10_aT_std": std[order],
        }
    )
