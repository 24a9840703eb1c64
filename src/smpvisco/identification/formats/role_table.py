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
(:data:`smpvisco.identification.formats.units.UNITS`, one spelling rule for every
reader). A unit that is neither in the header nor given, or an unknown or ambiguous one, is
an InputError naming file and column. Text files are read as instrument software exports
them (:mod:`~smpvisco.identification.formats.export_table`: encoding, delimiter, a units row
under the names, trailer lines); so are spreadsheets with a units row under the names.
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
from smpvisco.identification.formats.export_table import read_export_table
from smpvisco.identification.formats.table import excerpt
from smpvisco.identification.formats.units import ROLE_KIND, UNITS, canonical_unit

# Column names as common DMA software writes them (lower case, without unit).
ROLE_NAMES = {
    "time": ("time", "t", "step time", "reduced time"),
    "frequency": ("frequency", "freq", "f", "angular frequency", "omega", "ang. frequency"),
    "modulus": ("modulus", "relaxation modulus", "e", "e(t)", "e_relax"),
    "storage": ("storage_modulus", "storage modulus", "e'", "e_storage", "e_stor", "storage"),
    "loss": ("loss_modulus", "loss modulus", 'e"', "e''", "e_loss", "loss"),
    "complex": ("complex modulus", "complex_modulus", "e*", "|e*|"),
    "tan_delta": ("tan_delta", "tan delta", "tan(delta)", "tan d", "tand", "tan δ"),
    "temperature": ("temperature", "temp", "temp.", "ts", "measured temperature", "t_meas"),
    "setpoint": ("tr", "t_set", "temperature setpoint", "temperature_setpoint", "set point"),
    "segment": ("segment", "sweep", "step", "segment id", "set"),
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
    written: dict = field(default_factory=dict)  # name -> the header cell as written
    layout: dict = field(default_factory=dict)  # encoding, delimiter, header_rows, ...


def _split_header(cell) -> tuple[str, str | None]:
    m = _HEADER.match(str(cell))
    name, unit = m["name"].strip().lower(), m["unit"]
    return name, (unit.strip() if unit is not None else None)


def _table_from_cells(
    source, header, body: pd.DataFrame, rows, metadata, *, units_row=None, layout=None
) -> Table:
    """The table of a header (names, with their units unless a units row gives them)."""
    if units_row is None:
        names, units = zip(*(_split_header(c) for c in header), strict=True)
    else:
        names = tuple(str(c).strip().lower() for c in header)
        units = tuple(u if u is not None else "" for u in units_row)
    keys = _column_keys(source, names, [str(c).strip() for c in header], units_row is None)
    columns, unit_of, written = {}, {}, {}
    for k, (key, unit) in enumerate(zip(keys, units, strict=True)):
        if key:
            columns[key], unit_of[key] = body.iloc[:, k].reset_index(drop=True), unit
            written[key] = str(header[k]).strip()
    return Table(
        str(source), columns, unit_of, np.asarray(rows), metadata, written, dict(layout or {})
    )


def _column_keys(source, names, written, units_in_names: bool) -> list:
    """The key of each column: its lower-case name, except where two names differ only in
    case (Netzsch's ``f`` frequency and ``F`` force): the one written in lower case keeps
    the lower-case key, the other its name as written. Equal names are refused."""
    bare = [_split_header(w)[0] if units_in_names else w.strip().lower() for w in written]
    as_written = [
        (re.sub(r"\s*[\[(][^\[\]()]*[\])]\s*$", "", w) if units_in_names else w).strip()
        for w in written
    ]
    keys = list(names)
    for k, name in enumerate(names):
        if not name:
            continue
        same = [j for j, n in enumerate(names) if n == name]
        if len(same) == 1:
            continue
        if len({as_written[j] for j in same}) < len(same):
            raise InputError(source, "duplicate column name", where=f"column {name!r}")
        lower = [j for j in same if as_written[j] == bare[j]] or same[:1]
        if k != lower[0]:
            keys[k] = as_written[k]
    return keys


def _read_text(path: Path, header_rows) -> Table:
    text = read_export_table(path, header_rows)
    body = pd.DataFrame(text.cells, dtype=str)
    return _table_from_cells(
        path,
        text.names,
        body,
        text.rows,
        text.metadata,
        units_row=text.units_row,
        layout=text.layout,
    )


def _is_units_row(values) -> bool:
    """A spreadsheet row of units: some text, no number."""
    cells = [v for v in values if not (isinstance(v, float) and np.isnan(v)) and v is not None]
    return bool(cells) and all(isinstance(v, str) for v in cells)


def _read_spreadsheet(path: Path, sheet, header_rows) -> Table:
    # calamine for .xls: pandas deprecates its xlrd engine
    engine = "openpyxl" if path.suffix.lower() == ".xlsx" else "calamine"
    try:
        raw = pd.read_excel(path, sheet_name=sheet or 0, header=None, engine=engine, dtype=object)
    except (OSError, ValueError, KeyError, BadZipFile, CalamineError) as exc:
        raise InputError(path, f"cannot read the spreadsheet: {exc}") from None
    is_text = raw.map(lambda v: isinstance(v, str) and bool(v.strip()))
    found = np.flatnonzero(is_text.sum(axis=1).to_numpy() >= 2)
    if found.size == 0:
        raise InputError(path, "no header row (a row with at least two column names)")
    h = int(found[0])
    keep = [c for c in raw.columns if isinstance(raw.iat[h, c], str)]
    header = [raw.iat[h, c] for c in keep]
    units_row = None
    below = raw.iloc[h + 1, keep].tolist() if h + 1 < len(raw) else []
    if header_rows == 2 or (header_rows is None and below and _is_units_row(below)):
        units_row = ["" if not isinstance(u, str) else u.strip() for u in below]
        h += 1
    body = raw.iloc[h + 1 :].dropna(how="all")[keep]
    if body.empty:
        raise InputError(path, "no data rows below the header", where=f"row {h + 1}")
    layout = {"header_rows": 1 if units_row is None else 2, "sheet": sheet or 0}
    return _table_from_cells(
        path, header, body, body.index.to_numpy() + 1, {}, units_row=units_row, layout=layout
    )


def read_table(path, sheet=None, header_rows: int | None = None) -> Table:
    """Read a text table (``.csv``, ``.txt``, ...) or spreadsheet (``.xlsx``, ``.xls``).

    Parameters
    ----------
    path : str or Path
        The file.
    sheet : str or int, optional
        Spreadsheet sheet (default: the first).
    header_rows : int, optional
        1 (names) or 2 (names, then a row of units); default detected.

    Returns
    -------
    Table
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file not found")
    if path.suffix.lower() in (".xlsx", ".xls"):
        return _read_spreadsheet(path, sheet, header_rows)
    return _read_text(path, header_rows)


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
    # case tells a lone T (temperature) from a lone t (time), as instrument headers use them
    if role == "temperature":
        exact = [
            n
            for n, w in table.written.items()
            if _split_header(w)[0] == "t" and w.strip()[:1] == "T"
        ]
        if exact:
            return exact[0]
    names = [n for n in ROLE_NAMES[role] if n in table.columns]
    if role == "time":
        names = [n for n in names if not (n == "t" and table.written.get(n, "t")[:1] == "T")]
    return names[0] if names else None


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
    cells = table.columns[name]
    values = pd.to_numeric(cells, errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise InputError(
            table.source,
            f"non-numeric or missing value {excerpt(cells.iloc[bad[0]])} in column {name!r}",
            where=f"row {table.rows[bad[0]]}",
        )
    kind = ROLE_KIND.get(role)
    if kind is None:
        return values
    where = f"column {name!r}"
    header_unit, given = table.units.get(name), (units or {}).get(role)
    if header_unit == "" and kind != "tan_delta":
        header_unit = None  # a blank cell of a units row
    if (
        header_unit is not None
        and given is not None
        and canonical_unit(table.source, kind, header_unit, where)
        != canonical_unit(table.source, kind, given, where)
    ):
        raise InputError(
            table.source, f"unit {header_unit!r} in the header but {given!r} given", where
        )
    unit = header_unit if header_unit is not None else given
    if unit is None and kind == "tan_delta":
        unit = "-"
    if unit is None:
        raise InputError(
            table.source,
            f"no unit given (write it in the header as [unit] or set dataset.units.{role}; "
            f"one of {list(UNITS[kind])})",
            where,
        )
    scale, offset = UNITS[kind][canonical_unit(table.source, kind, unit, where)]
    with np.errstate(over="ignore"):
        out = values * scale + offset
    overflow = np.flatnonzero(~np.isfinite(out))
    if overflow.size:
        raise InputError(
            table.source,
            f"value overflows on conversion from {unit!r}",
            where=f"row {table.rows[overflow[0]]}",
        )
    return out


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
            table.source,
            f"{values[bad[0]]:.6g} in column {name!r} must be positive",
            where=f"row {table.rows[bad[0]]}",
        )
