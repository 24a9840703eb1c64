"""Instrument tables: CSV and spreadsheets read by column role, in package units.

A table is a header row and numeric rows, as DMA software exports them: CSV (``#`` lines
before the header are comments; ``# key [unit]: value`` lines are metadata), ``.xlsx``
(openpyxl) or ``.xls`` (calamine), first sheet unless named; in a spreadsheet the header is
the first row with at least two text cells, rows above it are skipped (instruments put a
title block there). A header cell is ``name [unit]`` or ``name (unit)``; names are matched
without case and unit. Each quantity the analysis needs is a *role* (``time``,
``frequency``, ``modulus``, ``storage``, ``loss``, ``complex``, ``tan_delta``,
``temperature``, ``segment``), found under the column name given in config
(``dataset.columns``) or else under the usual names of instrument exports
(:data:`ROLE_NAMES`); a header without unit takes the one given in ``dataset.units``.

Units are converted to the package's: s, rad/s, MPa, degC
(:data:`smpvisco.identification.formats.units.TABLE_UNITS`). A unit that is neither in the
header nor given, or an unknown one, is an InputError naming file and column.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from zipfile import BadZipFile

import numpy as np
import pandas as pd
from python_calamine import CalamineError

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.units import ROLE_KIND, TABLE_UNITS

# Column names as common DMA software writes them (lower case, without unit).
ROLE_NAMES = {
    "time": ("time", "t", "step time", "reduced time"),
    "frequency": ("frequency", "freq", "f", "angular frequency", "omega", "ang. frequency"),
    "modulus": ("modulus", "relaxation modulus", "e", "e(t)"),
    "storage": ("storage_modulus", "storage modulus", "e'", "e_storage", "storage"),
    "loss": ("loss_modulus", "loss modulus", 'e"', "e''", "e_loss", "loss"),
    "complex": ("complex modulus", "complex_modulus", "e*", "|e*|"),
    "tan_delta": ("tan_delta", "tan delta", "tan(delta)", "tan d", "tand", "tan δ"),
    "temperature": ("temperature", "temp", "temp.", "t_set", "temperature setpoint"),
    "segment": ("segment", "sweep", "step", "segment id"),
}


_HEADER = re.compile(r"^\s*(?P<name>.*?)\s*(?:[\[(](?P<unit>[^\[\]()]*)[\])])?\s*$")


_METADATA = re.compile(r"^#\s*(?P<key>[^:\[\]]+?)\s*(?:\[(?P<unit>[^\]]*)\])?\s*:\s*(?P<value>.*)$")


@dataclass(frozen=True)
class Table:
    """A table as read: columns by lower-case name, their units, file row numbers."""

    source: str
    columns: dict  # name -> pandas Series of text or numbers
    units: dict  # name -> unit string or None
    rows: np.ndarray  # 1-based row (line) of each data row in the file
    metadata: dict = field(default_factory=dict)  # key -> (value text, unit or None)


def _split_header(cell) -> tuple[str, str | None]:
    m = _HEADER.match(str(cell))
    name, unit = m["name"].strip().lower(), m["unit"]
    return name, (unit.strip() if unit is not None else None)


def _table_from_cells(source, header, body: pd.DataFrame, first_row: int, metadata) -> Table:
    names, units = zip(*(_split_header(c) for c in header), strict=True)
    columns, unit_of = {}, {}
    for k, (name, unit) in enumerate(zip(names, units, strict=True)):
        if not name:
            continue
        if name in columns:
            raise InputError(source, "column name used twice", where=f"column {name!r}")
        columns[name], unit_of[name] = body.iloc[:, k].reset_index(drop=True), unit
    rows = first_row + np.arange(len(body))
    return Table(str(source), columns, unit_of, rows, metadata)


def _read_csv(path: Path, delimiter: str) -> Table:
    try:
        lines = path.read_text(encoding="utf-8-sig").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, f"cannot read: {exc}") from None
    metadata, k = {}, 0
    while k < len(lines) and (lines[k].startswith("#") or not lines[k].strip()):
        m = _METADATA.match(lines[k])
        if m:
            metadata[m["key"].strip().lower()] = (m["value"].strip(), m["unit"])
        k += 1
    if k == len(lines):
        raise InputError(path, "no header row")
    header = [c.strip() for c in lines[k].split(delimiter)]
    body_lines = [(i, line) for i, line in enumerate(lines[k + 1 :], k + 2) if line.strip()]
    cells = [line.split(delimiter) for _, line in body_lines]
    bad = [i for (i, _), c in zip(body_lines, cells, strict=True) if len(c) != len(header)]
    if bad:
        raise InputError(path, f"expected {len(header)} fields", where=f"line {bad[0]}")
    body = pd.DataFrame(cells, dtype=str)
    if not body_lines:
        raise InputError(path, "no data rows")
    table = _table_from_cells(path, header, body, body_lines[0][0], metadata)
    return Table(
        table.source, table.columns, table.units, np.array([i for i, _ in body_lines]), metadata
    )


def _read_spreadsheet(path: Path, sheet) -> Table:
    # calamine for .xls: pandas deprecates its xlrd engine
    engine = "openpyxl" if path.suffix.lower() == ".xlsx" else "calamine"
    try:
        raw = pd.read_excel(path, sheet_name=sheet or 0, header=None, engine=engine, dtype=object)
    except (OSError, ValueError, KeyError, BadZipFile, CalamineError) as exc:
        raise InputError(path, f"cannot read the spreadsheet: {exc}") from None
    is_text = raw.map(lambda v: isinstance(v, str) and bool(v.strip()))
    header_rows = np.flatnonzero(is_text.sum(axis=1).to_numpy() >= 2)
    if header_rows.size == 0:
        raise InputError(path, "no header row (a row with at least two column names)")
    h = int(header_rows[0])
    body = raw.iloc[h + 1 :].dropna(how="all")
    keep = [c for c in raw.columns if isinstance(raw.iat[h, c], str)]
    header = [raw.iat[h, c] for c in keep]
    body = body[keep]
    if body.empty:
        raise InputError(path, "no data rows below the header", where=f"row {h + 1}")
    table = _table_from_cells(path, header, body, h + 2, {})
    return Table(table.source, table.columns, table.units, body.index.to_numpy() + 1, {})


def read_table(path, sheet=None, delimiter: str = ",") -> Table:
    """Read a CSV (``.csv``, ``.txt``) or spreadsheet (``.xlsx``, ``.xls``) table.

    Parameters
    ----------
    path : str or Path
        The file.
    sheet : str or int, optional
        Spreadsheet sheet (default: the first).
    delimiter : str
        CSV field separator.

    Returns
    -------
    Table
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file not found")
    if path.suffix.lower() in (".xlsx", ".xls"):
        return _read_spreadsheet(path, sheet)
    return _read_csv(path, delimiter)


def find_column(table: Table, role: str, columns: Mapping | None = None) -> str | None:
    """The column name of ``role``: the configured one, else the first usual name present.

    Parameters
    ----------
    table : Table
        The table read.
    role : str
        One of :data:`ROLE_NAMES`.
    columns : mapping, optional
        ``dataset.columns``: role -> column name.

    Returns
    -------
    str or None
        None when the role is absent (a configured name that is absent is an error).
    """
    given = (columns or {}).get(role)
    if given:
        name = _split_header(given)[0]
        if name not in table.columns:
            raise InputError(
                table.source,
                f"the configured {role} column is missing (columns: {sorted(table.columns)})",
                where=f"column {name!r}",
            )
        return name
    return next((n for n in ROLE_NAMES[role] if n in table.columns), None)


def numeric(table: Table, name: str, role: str, units: Mapping | None = None) -> np.ndarray:
    """Column ``name`` as finite numbers in package units (s, rad/s, MPa, degC).

    Parameters
    ----------
    table : Table
        The table read.
    name : str
        Column name (from :func:`find_column`).
    role : str
        Its role, which sets the kind of unit.
    units : mapping, optional
        ``dataset.units``: role -> unit for a header without one.

    Returns
    -------
    numpy.ndarray
    """
    values = pd.to_numeric(table.columns[name], errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise InputError(
            table.source,
            f"not a number: {table.columns[name].iloc[bad[0]]!r}",
            where=f"row {table.rows[bad[0]]}, column {name!r}",
        )
    kind = ROLE_KIND.get(role)
    if kind is None:
        return values
    header_unit, given = table.units.get(name), (units or {}).get(role)
    if header_unit is not None and given is not None and header_unit.lower() != given.lower():
        raise InputError(
            table.source,
            f"unit {header_unit!r} in the header but {given!r} in config",
            where=f"column {name!r}",
        )
    unit = header_unit if header_unit is not None else given
    if unit is None and kind == "tan_delta":
        unit = "-"
    known = TABLE_UNITS[kind]
    if unit is None or unit.lower() not in known:
        raise InputError(
            table.source,
            f"{'no unit' if unit is None else f'unknown unit {unit!r}'} for the {role} column "
            f"(one of {sorted(known)}; write it in the header as [unit] or set dataset.units)",
            where=f"column {name!r}",
        )
    factor = known[unit.lower()]
    return values + factor if kind == "temperature" else values * factor


def required_column(table, role, columns) -> str:
    name = find_column(table, role, columns)
    if name is None:
        raise InputError(
            table.source,
            f"no {role} column (columns: {sorted(table.columns)}; map it in dataset.columns)",
        )
    return name


def check_positive(table, name, values) -> None:
    bad = np.flatnonzero(values <= 0)
    if bad.size:
        raise InputError(
            table.source, "must be positive", where=f"row {table.rows[bad[0]]}, column {name!r}"
        )
