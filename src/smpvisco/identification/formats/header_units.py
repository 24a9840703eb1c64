"""The header of a text table: its names, their units, and a row of units under the names
(pyvisco's and many instruments' exports): ``t,E_relax,T,Set`` then ``s,MPa,°C,-``.

:func:`parse_header` reads the names row (``name [unit]`` cells).

:func:`units_row_fields` tells such a row from a data row (no field of it reads as a
number); :func:`merge_units_row` completes the names row's units from it. Names are
matched case-insensitively (:func:`case_insensitive_names`).
"""

from __future__ import annotations

import re
from pathlib import Path

from smpvisco.core.errors import InputError

_FIELD_SEPARATORS = re.compile(r"[,;\t]")
_MAX_ECHO = 40
# ``name [unit]`` or ``name (unit)`` (the parenthesis after a space: ``E(t)`` is a name)
_HEADER_CELL = re.compile(
    r"^\s*(?P<name>[^\[\]]*?)\s*(?:\[(?P<unit>[^\[\]]*)\]|\s\((?P<punit>[^()]*)\))?\s*$"
)


def _excerpt(text) -> str:
    """As :func:`smpvisco.identification.formats.table.excerpt` (which imports this module)."""
    text = str(text)
    if len(text) <= _MAX_ECHO:
        return repr(text)
    return f"{text[:_MAX_ECHO]!r}... ({len(text)} characters)"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def units_row_fields(line: str) -> list | None:
    """The fields of ``line`` (the line under the names) if it is a units row, else None.

    A units row is not blank, not a ``#`` comment, and none of its fields is a number."""
    line = line.strip()
    if not line or line.startswith("#"):
        return None
    fields = [f.strip().strip('"') for f in _FIELD_SEPARATORS.split(line)]
    if any(_is_number(f) for f in fields if f):
        return None
    return fields


def merge_units_row(path: Path, names, units, row, row_number: int) -> list:
    """Units of the names row completed from the units row under it (``row``, at file line
    ``row_number``); both for one column must agree. A field of '-' or blank gives no unit
    (an id or a ratio), brackets and parentheses around a unit are dropped."""
    if len(row) != len(names):
        raise InputError(
            path,
            f"units row has {len(row)} fields where the header has {len(names)}",
            where=f"row {row_number}",
        )
    merged = []
    for k, (name, in_header, below) in enumerate(zip(names, units, row, strict=True)):
        below = below.strip("[]() ") or None
        below = None if below == "-" else below
        if in_header is not None and below is not None and in_header != below:
            raise InputError(
                path,
                f"column {_excerpt(name)}: unit {in_header!r} in the header but {below!r} in the "
                "units row under it",
                where=f"row {row_number}, column {k + 1}",
            )
        merged.append(in_header if in_header is not None else below)
    return merged


def case_insensitive_names(names) -> list:
    """The names in lower case, except those that lower case would merge with another:
    a file may tell columns apart by case alone (pyvisco's time ``t`` and temperature
    ``T``), and those keep their case."""
    lower = [name.lower() for name in names]
    return [low if lower.count(low) == 1 else n for n, low in zip(names, lower, strict=True)]


def parse_header(path: Path, header: str, delimiter: str, header_row: int, units_row=None):
    """Names (:func:`case_insensitive_names`) and units of a header line ``name [unit]`` or
    ``name (unit)``, the units completed from ``units_row`` (the row under the names, at
    file line ``header_row``) where given; a bad cell or a duplicate name raises."""
    names, units = [], []
    for k, cell in enumerate(header.split(delimiter)):
        cell = cell.strip().strip('"').strip("'")
        match = _HEADER_CELL.match(cell)
        if match is None or not match["name"]:
            raise InputError(
                path,
                f"cannot read header cell {_excerpt(cell)} (expected 'name [unit]')",
                where=f"row {header_row}, column {k + 1}",
            )
        names.append(match["name"].strip())
        unit = match["unit"] if match["unit"] is not None else match["punit"]
        units.append(unit.strip() if unit is not None else None)
    names = case_insensitive_names(names)
    if units_row is not None:
        units = merge_units_row(path, names, units, units_row, header_row)
    seen = set()
    for name in names:
        if name in seen:
            raise InputError(path, "duplicate column", where=f"column {_excerpt(name)}")
        seen.add(name)
    return names, units
