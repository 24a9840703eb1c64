"""Long-format relaxation tables, as other DMA tools export them.

One row per sample: time, modulus, temperature and a set/segment id (column names and
units configurable; other columns are ignored and listed). Rows of a segment need not be
contiguous nor sorted by time. Each segment becomes a :class:`RawSegment` carrying the
modulus directly (no strain: no rise correction).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.segments import ColumnOptions, RawSegment, map_columns
from smpvisco.identification.formats.table import (
    CHUNK_ROWS,
    check_not_negative,
    excerpt,
    read_text_table,
    segment_label,
    sort_by_time,
)
from smpvisco.identification.formats.units import convert_units

LONG_ROLES = ("time", "modulus", "temperature", "segment")


_LONG_ROLE_UNITS = {
    "time": "time",
    "modulus": "modulus",
    "temperature": "temperature",
    "segment": None,
}


def read_long_table(
    path,
    columns: Mapping | None = None,
    units: Mapping | None = None,
    delimiter: str = ",",
    *,
    chunk_rows: int | None = None,
) -> list[RawSegment]:
    """Read a long-format table (time, modulus, temperature, segment id per row).

    ``columns`` maps the roles ``time``, ``modulus``, ``temperature``, ``segment`` to the
    header names (case-insensitive, without the bracketed unit); defaults are the role
    names.  ``units`` gives a unit per role when the header has none; a unit in both
    places must agree.  Extra columns are ignored (other tools export many) and listed.
    Rows of a segment need not be contiguous nor sorted by time; repeated times within a
    segment are refused.  The file is parsed ``chunk_rows`` rows at a time (default
    ``CHUNK_ROWS``).
    """
    path = Path(path)
    chunk_rows = chunk_rows or CHUNK_ROWS
    mapping = {}

    def choose(names, header_units, comments):
        wanted, unit_for, ignored = map_columns(
            path, names, header_units, _LONG_ROLE_UNITS, ColumnOptions(columns, units)
        )
        mapping.update(wanted=wanted, units=unit_for, ignored=ignored)
        return [wanted[r] for r in ("time", "modulus", "temperature")], [wanted["segment"]]

    table = read_text_table(path, delimiter, choose, chunk_rows)
    wanted, rows = mapping["wanted"], table.rows
    values = {
        role: convert_units(path, role, mapping["units"][role], table.cells[wanted[role]], "", rows)
        for role in ("time", "modulus", "temperature")
    }
    check_not_negative(path, values["time"], rows)
    codes, labels = table.cells[wanted["segment"]]
    del table
    if "" in labels:
        first = int(np.argmax(codes == list(labels).index("")))
        raise InputError(path, "missing segment id", where=f"row {rows[first]}")
    # Rows grouped by segment (stable: file order within each), one column at a time, so
    # every segment is a slice of the grouped columns and no column is held twice.  Line
    # numbers without a gap (no blank or comment line) are the first one + the row index.
    bounds = np.concatenate(([0], np.cumsum(np.bincount(codes, minlength=len(labels)))))
    first = int(rows[0]) if rows[-1] - rows[0] == rows.size - 1 else None
    if first is not None:
        del rows
    grouped = np.argsort(codes, kind="stable")
    del codes
    for role in values:
        values[role] = values[role][grouped]
    if first is None:
        rows = rows[grouped]
    else:
        grouped += first
        rows = grouped
    del grouped
    return [
        _long_segment(path, label, values, rows, slice(bounds[k], bounds[k + 1]), mapping)
        for k, label in enumerate(labels)
    ]


def _long_segment(path, label, values, rows, part: slice, mapping) -> RawSegment:
    """One segment of a long table: its slice of the grouped columns, sorted by time."""
    time, rows = values["time"][part], rows[part]
    order = sort_by_time(path, time, rows, what=f"time of segment {excerpt(label)}")
    take = slice(None) if order is None else order
    return RawSegment(
        source=str(path),
        segment=segment_label(label),
        time_s=time[take],
        temperature_C=values["temperature"][part][take],
        rows=rows[take],
        modulus_MPa=values["modulus"][part][take],
        metadata={"segment_id": str(label)},
        ignored_columns=tuple(mapping["ignored"]),
        time_sorted=order is not None,
    )
