"""Segment CSVs (``# format: smpvisco-dma-segment/1``): one isothermal relaxation segment per file.

``#`` metadata lines ``key [unit]: value`` and the columns ``time``, ``temperature``,
``strain``, ``stress``, each with its unit in brackets (time s|min, temperature degC|K,
strain %|-, stress Pa|kPa|MPa|GPa), read into a :class:`RawSegment` in package units.
Every problem raises :class:`smpvisco.core.errors.InputError` naming file, row or column.

Time origin: the start of the strain rise.  The strain of a real step rises linearly from
0 to eps0 over a finite rise time t_r; t_r and the origin are detected by a straight-line
fit through the samples inside the rise (5..95 % of the hold strain), or t_r is taken
from the ``rise_time`` metadata when present.  (The rise correction itself is applied when
the segments are prepared, :mod:`smpvisco.identification.segments`.)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from smpvisco.core.errors import InputError
from smpvisco.identification.formats import checks
from smpvisco.identification.formats.metadata import parse_metadata
from smpvisco.identification.formats.table import (
    CHUNK_ROWS,
    check_not_negative,
    excerpt,
    read_text_table,
    segment_label,
    sort_by_time,
)
from smpvisco.identification.formats.units import canonical_unit, convert_units

SEGMENT_FORMAT = "smpvisco-dma-segment/1"


SEGMENT_COLUMNS = ("time", "temperature", "strain", "stress")


# Samples between these fractions of the hold strain are taken to lie on the linear rise;
# the margins keep the corners of the ramp (and strain noise near 0 and eps0) out of the fit.
_RAMP_LOW, _RAMP_HIGH = 0.05, 0.95


# Samples between these fractions of the hold strain are taken to lie on the linear rise;
# the margins keep the corners of the ramp (and strain noise near 0 and eps0) out of the fit.
_RAMP_LOW, _RAMP_HIGH = 0.05, 0.95


@dataclass(frozen=True)
class RawSegment:
    """One isothermal segment as read from a file, in package units, not yet trimmed.

    ``time_s`` counts from the start of the strain rise (segment CSVs) or is the table's
    time (long tables).  ``rows`` holds the 1-based line number of each sample in the file.
    Either ``stress_MPa`` and ``strain`` (segment CSVs) or ``modulus_MPa`` (long tables)
    are set.
    """

    source: str
    segment: int | str
    time_s: np.ndarray
    temperature_C: np.ndarray
    rows: np.ndarray
    stress_MPa: np.ndarray | None = None
    strain: np.ndarray | None = None
    modulus_MPa: np.ndarray | None = None
    rise_time_s: float | None = None
    rise_time_source: str | None = None  # "metadata", "strain" or None (long tables)
    rise_time_detected_s: float | None = None
    time_origin_s: float = 0.0  # file time at the start of the rise
    time_origin_method: str = "file"
    metadata: dict = field(default_factory=dict)
    ignored_columns: tuple = ()  # columns of the file that no role maps to
    time_sorted: bool = False  # the file's rows were not in ascending time
    pre_trigger_rows: int = 0  # rows before the step with negative time, dropped


def _detect_rise(path, time, strain, rows, metadata_rise):
    """Time origin (start of the rise), rise time and how they were found.

    The rise samples (5..95 % of the hold strain, before the strain first reaches 95 %) are
    fitted with a straight line eps / eps_hold = (t - t0) / t_r.
    """
    eps_ref = float(np.median(strain[time.size // 2 :]))
    if eps_ref == 0.0:
        raise InputError(path, "the hold strain is zero: no strain step", where="column 'strain'")
    end = _first_at_or_above(strain, eps_ref, _RAMP_HIGH)
    fraction = strain[:end] / eps_ref
    in_ramp = np.flatnonzero(fraction > _RAMP_LOW)
    detected = None
    if in_ramp.size >= 2:
        slope, intercept = np.polyfit(time[in_ramp], fraction[in_ramp], 1)
        if not slope > 0:
            raise InputError(
                path,
                "the strain does not rise towards the hold strain",
                where=f"row {rows[in_ramp[0]]}",
            )
        t0, detected = -intercept / slope, 1.0 / slope
        method = "strain ramp fit"
    elif metadata_rise is None:
        raise InputError(
            path,
            "cannot determine the rise time: no 'rise_time' metadata and the strain rise is "
            f"resolved by {in_ramp.size} sample(s) (2 needed)",
            where="column 'strain'",
        )
    elif in_ramp.size == 1:
        k = in_ramp[0]
        t0, method = time[k] - fraction[k] * metadata_rise, "one rise sample + metadata"
    elif end > 0:
        # Only pre-step samples: the rise lies between the last of them and the first hold
        # sample; assume it ended at that hold sample (error < one sampling interval).
        t0 = max(time[end - 1], time[end] - metadata_rise)
        method = "first hold sample - metadata rise time"
    else:
        t0, method = 0.0, "file (record starts in the hold)"
    if metadata_rise is not None:
        return float(t0), float(metadata_rise), "metadata", detected, method
    return float(t0), float(detected), "strain", detected, method


def _first_at_or_above(strain, eps_ref: float, level: float) -> int:
    """``argmax(strain / eps_ref >= level)`` (0 when no sample gets there), chunk by chunk."""
    for k in range(0, strain.size, CHUNK_ROWS):
        reached = np.flatnonzero(strain[k : k + CHUNK_ROWS] / eps_ref >= level)
        if reached.size:
            return k + int(reached[0])
    return 0


def map_columns(path, names, header_units, roles, options):
    """Header name of each role and the canonical unit of each role that has one.

    ``options.columns`` maps roles to header names (case-insensitive, default: the role);
    ``options.units`` gives a role's unit when the header has none; a unit in both places
    must agree.  Returns ``(wanted, unit_for, ignored)`` with ``ignored`` the other columns.
    """
    columns, units = dict(options.columns or {}), dict(options.units or {})
    for role in list(columns) + list(units):
        if role not in roles:
            raise InputError(path, f"unknown column role {role!r}, expected {list(roles)}")
    given_names = {role: str(columns.get(role, role)).strip() for role in roles}
    # exact case first: a header may tell columns apart by case alone (header_units.parse_header)
    wanted = {role: n if n in names else n.lower() for role, n in given_names.items()}
    for role, name in wanted.items():
        if name not in names:
            what = "missing column" if name == role else f"missing column (the {role} column)"
            raise InputError(path, what, where=f"column {excerpt(name)}")
    unit_for = {}
    for role, kind in roles.items():
        if kind is None:
            continue
        where = f"column {wanted[role]!r}"
        in_header, given = header_units[names.index(wanted[role])], units.get(role)
        if in_header is not None and given is not None:
            if canonical_unit(path, kind, in_header, where) != canonical_unit(
                path, kind, given, where
            ):
                raise InputError(
                    path, f"unit {in_header!r} in the header but {given!r} given", where
                )
        unit_for[role] = canonical_unit(path, kind, in_header or given, where)
    ignored = [name for name in names if name not in wanted.values()]
    return wanted, unit_for, ignored


@dataclass(frozen=True)
class ColumnOptions:
    """Column names (role -> header name) and units (role -> unit) given in config."""

    columns: Mapping | None = None
    units: Mapping | None = None


_SEGMENT_ROLES = {name: name for name in SEGMENT_COLUMNS}


def read_segment_csv(
    path,
    columns: Mapping | None = None,
    units: Mapping | None = None,
    *,
    chunk_rows: int | None = None,
):
    """Read one segment CSV (format ``smpvisco-dma-segment/1``) into package units.

    ``columns`` maps ``time``, ``temperature``, ``strain``, ``stress`` to header names;
    ``units`` gives their units when the header has none.  Other columns are ignored and
    listed in ``RawSegment.ignored_columns``; a record with unsorted time is sorted
    (``RawSegment.time_sorted``); negative and repeated times are refused.  The file is
    parsed ``chunk_rows`` rows at a time (default ``CHUNK_ROWS``; the result does not
    depend on it).
    """
    path = Path(path)
    chunk_rows = chunk_rows or CHUNK_ROWS
    mapping = {}

    def choose(names, header_units, comments):
        metadata = parse_metadata(path, comments)
        fmt = metadata.get("format")
        if fmt is not None and fmt != SEGMENT_FORMAT:
            raise InputError(
                path, f"format {excerpt(fmt)} is not {SEGMENT_FORMAT!r}", where="metadata"
            )
        # Units are checked before the cells, so a wrong header is reported as such.
        wanted, unit_for, ignored = map_columns(
            path, names, header_units, _SEGMENT_ROLES, ColumnOptions(columns, units)
        )
        mapping.update(metadata=metadata, wanted=wanted, units=unit_for, ignored=ignored)
        return list(wanted.values()), []

    table = read_text_table(path, ",", choose, chunk_rows)
    wanted, rows = mapping["wanted"], table.rows
    values = {
        role: convert_units(
            path, role, mapping["units"][role], table.cells[wanted[role]], "", rows=rows
        )
        for role in SEGMENT_COLUMNS
    }
    del table  # its cells are the columns of `values` (converted in place)
    values, rows, pre_trigger = _drop_pre_trigger(values, rows)
    mapping["pre_trigger_rows"] = pre_trigger
    check_not_negative(path, values["time"], rows)
    order = sort_by_time(path, values["time"], rows)
    if order is not None:
        values = {role: v[order] for role, v in values.items()}
        rows = rows[order]
    return _raw_segment(path, values, rows, mapping, time_sorted=order is not None)


def _drop_pre_trigger(values, rows):
    """Rows logged before the step (negative time, strain still below the rise's start):
    dropped, as the rise trimming always dropped them; counted for the ingest report."""
    time, strain = values["time"], values["strain"]
    negative = time < 0
    if not negative.any():
        return values, rows, 0
    eps_ref = float(np.median(strain[time.size // 2 :]))
    before = negative & (np.abs(strain) <= _RAMP_LOW * abs(eps_ref))
    if not before.any():
        return values, rows, 0
    keep = ~before
    return {role: v[keep] for role, v in values.items()}, rows[keep], int(before.sum())


# A rise time from the strain samples this many times the metadata's (or its inverse) is a
# time column in another unit than its header says (ms under [s]), not a slow actuator.
_RISE_UNIT_RATIO = 10.0


def _check_rise_against_metadata(path, t_rise_meta, detected) -> None:
    if t_rise_meta is None or detected is None or not t_rise_meta > 0 or not detected > 0:
        return
    ratio = detected / t_rise_meta
    if ratio > _RISE_UNIT_RATIO or ratio < 1.0 / _RISE_UNIT_RATIO:
        raise InputError(
            path,
            f"rise time {t_rise_meta:.4g} s in the metadata but {detected:.4g} s from the "
            f"strain samples ({ratio:.3g} times): is the time in the unit its header says?",
            where="column 'time'",
        )


def _check_hold_jumps(path, values, rows, chunk_rows: int | None = None) -> None:
    """A stress that jumps by decades between neighbouring hold samples is a unit change
    inside the file (rows in Pa under an MPa header), named by its raw row.  The hold is
    checked ``chunk_rows`` samples at a time (each block with the sample before it), so a
    large file is not copied."""
    strain, stress = values["strain"], values["stress"]
    eps_ref = float(np.median(strain[strain.size // 2 :]))
    if eps_ref == 0.0:
        return  # refused by the rise detection ("no strain step")
    start = _first_at_or_above(strain, eps_ref, _RAMP_HIGH)
    step = chunk_rows or CHUNK_ROWS
    for k in range(start, stress.size, step):
        lo = max(start, k - 1)
        checks.check_jumps(path, stress[lo : k + step], rows[lo : k + step], "stress")


def _raw_segment(path, values, rows, mapping, time_sorted) -> RawSegment:
    metadata = mapping["metadata"]
    time = values["time"]
    t0, t_rise, rise_source, detected, method = _detect_rise(
        path, time, values["strain"], rows, metadata.get("rise_time_s")
    )
    if not t_rise >= 0:
        raise InputError(path, f"rise time {t_rise!r} s is negative", where="metadata")
    _check_rise_against_metadata(path, metadata.get("rise_time_s"), detected)
    _check_hold_jumps(path, values, rows)
    if time.base is None and time.flags.writeable:
        time -= t0  # the reader's own array: shifted in place, not copied
    else:
        time = time - t0
    return RawSegment(
        source=str(path),
        segment=segment_label(metadata.get("segment", path.stem)),
        time_s=time,
        temperature_C=values["temperature"],
        rows=rows,
        stress_MPa=values["stress"],
        strain=values["strain"],
        rise_time_s=t_rise,
        rise_time_source=rise_source,
        rise_time_detected_s=detected,
        time_origin_s=t0,
        time_origin_method=method,
        metadata=metadata,
        ignored_columns=tuple(mapping["ignored"]),
        time_sorted=time_sorted,
        pre_trigger_rows=mapping.get("pre_trigger_rows", 0),
    )
