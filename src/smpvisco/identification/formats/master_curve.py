"""An already shifted master curve as input (``dataset.format: master_curve``).

The table (CSV or spreadsheet, :mod:`smpvisco.identification.formats.role_table`) holds one
curve at T_ref: ``time`` and ``modulus`` (relaxation), or ``frequency`` with ``storage``
and ``loss`` (or ``complex`` and ``tan_delta``). Shifting is skipped; the rest of the chain
runs on it (:mod:`smpvisco.identification.shift.by_format`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.formats import checks
from smpvisco.identification.formats.domain import check_frequency, check_relaxation
from smpvisco.identification.formats.role_table import (
    check_positive,
    find_column,
    numeric,
    read_table,
    required_column,
)
from smpvisco.identification.formats.sweeps import moduli

MASTER_LABEL = "master"


def read_master_curve(
    path,
    columns: Mapping | None = None,
    units: Mapping | None = None,
    sheet=None,
    header_rows: int | None = None,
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
    header_rows : int, optional
        1 or 2 (names, then units); default detected.

    Returns
    -------
    pandas.DataFrame
        ``time_s, modulus_MPa`` (relaxation) or ``omega_rad_s, storage_MPa, loss_MPa``
        (frequency), sorted, with the domain in ``frame.attrs["domain"]``.
    """
    table = read_table(path, sheet=sheet, header_rows=header_rows)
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
        order = np.argsort(t, kind="stable")
        checks.check_axis(path, t, table.rows, "time", "s")
        checks.check_modulus(path, E[order], table.rows[order], modulus)
        check_relaxation(path, t, E)
        frame = pd.DataFrame({"time_s": t[order], "modulus_MPa": E[order]})
        frame.attrs["domain"] = "time"
        return frame

    omega = numeric(table, freq, "frequency", units)
    check_positive(table, freq, omega)
    mod = moduli(table, columns, units)
    order = np.argsort(omega, kind="stable")
    checks.check_axis(path, omega, table.rows, "frequency", "rad/s")
    for role in ("storage", "loss", "complex"):
        if mod[role] is not None and np.isfinite(mod[role]).any():
            checks.check_modulus(
                path, mod[role][order], table.rows[order], mod["columns"].get(role, role)
            )
    if np.isfinite(mod["storage"]).all():
        check_frequency(path, omega, mod["storage"])
    frame = pd.DataFrame(
        {
            "omega_rad_s": omega[order],
            "storage_MPa": mod["storage"][order],
            "loss_MPa": mod["loss"][order],
        }
    )
    if mod["complex"] is not None:
        frame["complex_MPa"] = mod["complex"][order]
    frame.attrs["channels"] = mod["channels"]
    frame.attrs["domain"] = "frequency"
    return frame
