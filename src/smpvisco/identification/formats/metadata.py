"""Metadata lines of a segment or sweep CSV: ``# key [unit]: value``.

Keys are folded to lower case with ``_`` for blanks; the keys of a physical quantity
(:data:`NUMERIC_METADATA`: set point, strain step, rise and hold time) are numbers
converted to the package units, the others are kept as text (with their unit, if any).
A comment line that is not ``key: value`` is free text and ignored.
"""

from __future__ import annotations

import re
from pathlib import Path

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.table import excerpt
from smpvisco.identification.formats.units import convert_units

# Metadata keys that carry a physical quantity: (kind of unit, name in RawSegment.metadata).
_NUMERIC_METADATA = {
    "temperature_setpoint": ("temperature", "temperature_setpoint_C"),
    "strain_step": ("strain", "strain_step"),
    "rise_time": ("time", "rise_time_s"),
    "hold_time": ("time", "hold_time_s"),
}


_METADATA = re.compile(
    r"^#\s*(?P<key>[^:\[\]]+?)\s*(?:\[(?P<unit>[^\]]*)\])?\s*:\s*(?P<value>.*?)\s*$"
)


def parse_metadata(path: Path, comments) -> dict:
    meta = {}
    for lineno, line in comments:
        match = _METADATA.match(line)
        if match is None:
            continue  # free-text comment
        key = re.sub(r"\s+", "_", match["key"].strip().lower())
        unit = match["unit"].strip() if match["unit"] is not None else None
        value = match["value"]
        if key in _NUMERIC_METADATA:
            kind, name = _NUMERIC_METADATA[key]
            try:
                number = float(value)
            except ValueError:
                raise InputError(
                    path,
                    f"metadata {key!r}: {excerpt(value)} is not a number",
                    where=f"row {lineno}",
                ) from None
            meta[name] = float(convert_units(path, kind, unit, number, f"row {lineno}"))
        else:
            meta[key] = value if unit is None else f"{value} [{unit}]"
    return meta
