"""An already shifted master curve as input (``dataset.format: master_curve``).

The table (CSV or spreadsheet, :mod:`smpvisco.identification.formats.role_table`) holds one
curve at T_ref: ``time`` and ``modulus`` (relaxation), or ``frequency`` with ``storage``
and ``loss`` (or ``complex`` and ``tan_delta``). Shifting is skipped; the rest of the chain
runs on it (:mod:`smpvisco.identification.by_format`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.domain import check_frequency, check_relaxation
from smpvisco.identification.formats.role_table import (
    check_positive,
    find_column,
    numeric,
    read_table,
    required_column,
)
from smpvisco.identification.formats.sweeps import storage_and_loss

MASTER_LABEL = "master"


def read_master_curve(
    path, columns: Mapping | None = None, units: Mapping | None = None, sheet=None
) -> pd.DataFrame:
    """The master-curve table in package units.

    Parameters
    ----------
    path : str or Path
        CSV or spreadsheet.
    columns, units : mapping, optional
        ``dataset.columns`` / ``dataset.units`` (role -> name / unit).
    sheet : str or int, optional
        Spreadsheet sheet.

    Returns
    -------
    pandas.DataFrame
        ``time_s, modulus_MPa`` (relaxation) or ``omega_rad_s, storage_MPa, loss_MPa``
        (frequency), sorted, with the domain in ``frame.attrs["domain"]``.
    """
    table = read_table(path, sheet=sheet)
    time = find_column(table, "time", columns)
    freq = find_column(table, "frequency", columns)
    if (time is None) == (freq is None):
        raise InputError(
            path,
            "need exactly one of a time or a frequency column "
            f"(columns: {sorted(table.columns)}; map them in dataset.columns)",
        )
    if time is not None:
        modulus = required_column(table, "modulus", columns)
        t = numeric(table, time, "time", units)
        E = numeric(table, modulus, "modulus", units)
        check_positive(table, time, t)
        check_positive(table, modulus, E)
        check_relaxation(path, t, E)
        order = np.argsort(t, kind="stable")
        frame = pd.DataFrame({"time_s": t[order], "modulus_MPa": E[order]})
        frame.attrs["domain"] = "time"
        return frame

    omega = numeric(table, freq, "frequency", units)
    check_positive(table, freq, omega)
    storage, loss = storage_and_loss(table, columns, units)
    check_frequency(path, omega, storage)
    order = np.argsort(omega, kind="stable")
    frame = pd.DataFrame(
        {"omega_rad_s": omega[order], "storage_MPa": storage[order], "loss_MPa": loss[order]}
    )
    frame.attrs["domain"] = "frequency"
    return frame
