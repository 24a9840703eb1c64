"""Measured DMA temperature sweeps (``# format: smpvisco-dma-sweep/1``).

Columns ``temperature``, ``storage_modulus``, ``loss_modulus``, ``tan_delta`` with units in
brackets; read for the comparison of the predicted sweep with a measured one.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.metadata import parse_metadata
from smpvisco.identification.formats.table import excerpt, read_text_table
from smpvisco.identification.formats.units import canonical_unit, convert_units

SWEEP_FORMAT = "smpvisco-dma-sweep/1"


SWEEP_COLUMNS = {
    "temperature": "temperature",
    "storage_modulus": "stress",
    "loss_modulus": "stress",
    "tan_delta": None,
}


def read_temperature_sweep(path) -> pd.DataFrame:
    """Read a measured DMA temperature sweep (format ``smpvisco-dma-sweep/1``).

    Columns ``temperature [degC|K]``, ``storage_modulus [Pa|kPa|MPa|GPa]``,
    ``loss_modulus [...]`` and ``tan_delta [-]``; returns a frame ``temperature_C,
    storage_MPa, loss_MPa, tan_delta`` sorted by temperature.  The heating must be
    monotonic and the storage modulus positive (rows named otherwise).  Other columns are
    ignored.
    """
    path = Path(path)
    units = {}

    def choose(names, header_units, comments):
        fmt = parse_metadata(path, comments).get("format")
        if fmt is not None and fmt != SWEEP_FORMAT:
            raise InputError(
                path, f"format {excerpt(fmt)} is not {SWEEP_FORMAT!r}", where="metadata"
            )
        for name in SWEEP_COLUMNS:
            if name not in names:
                raise InputError(path, "missing column", where=f"column {name!r}")
        for name, kind in SWEEP_COLUMNS.items():
            if kind is not None:
                where = f"column {name!r}"
                units[name] = canonical_unit(path, kind, header_units[names.index(name)], where)
        return list(SWEEP_COLUMNS), []

    table = read_text_table(path, ",", choose)
    values = {
        name: table.cells[name]
        if kind is None
        else convert_units(path, kind, units[name], table.cells[name], "", rows=table.rows)
        for name, kind in SWEEP_COLUMNS.items()
    }
    _check_increasing(path, values["temperature"], table.rows, what="temperature", unit="degC")
    bad = np.flatnonzero(values["storage_modulus"] <= 0)
    if bad.size:
        raise InputError(
            path, "storage modulus must be positive", where=f"row {table.rows[bad[0]]}"
        )
    return pd.DataFrame(
        {
            "temperature_C": values["temperature"],
            "storage_MPa": values["storage_modulus"],
            "loss_MPa": values["loss_modulus"],
            "tan_delta": values["tan_delta"],
        }
    )


def _check_increasing(path, values, rows, what, unit):
    bad = np.flatnonzero(np.diff(values) <= 0)
    if bad.size:
        k = bad[0] + 1
        raise InputError(
            path,
            f"{what} not strictly increasing ({values[k - 1]:.6g} {unit}, then "
            f"{values[k]:.6g} {unit})",
            where=f"row {rows[k]}",
        )
