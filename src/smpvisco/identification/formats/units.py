"""Unit spellings and conversions to the package units (s, degC, strain fraction, MPa, rad/s).

Two tables, kept apart because they accept different spellings and merging them would
change what is accepted:

- :data:`UNITS` (segment CSVs, long tables, temperature sweeps): ``value * scale +
  offset`` per canonical name; :func:`canonical_unit` matches the exact name, then
  case-insensitively where unambiguous, plus :data:`UNIT_ALIASES`; a stress unit with a
  lower-case ``m`` is refused (milli- or megapascal);
- :data:`TABLE_UNITS` (instrument tables by column role: frequency sweeps, master curves,
  shift factors): lower-case names only, a factor (an offset for temperatures), with the
  kind of unit of each role in :data:`ROLE_KIND`.
"""

from __future__ import annotations

import math

import numpy as np

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.table import excerpt

# Unit conversions to the package units: value_internal = value * scale + offset.
TIME_UNITS = {"s": (1.0, 0.0), "min": (60.0, 0.0)}


TEMPERATURE_UNITS = {"degC": (1.0, 0.0), "K": (1.0, -273.15)}


STRAIN_UNITS = {"%": (0.01, 0.0), "-": (1.0, 0.0)}


STRESS_UNITS = {"Pa": (1e-6, 0.0), "kPa": (1e-3, 0.0), "MPa": (1.0, 0.0), "GPa": (1e3, 0.0)}


UNITS = {
    "time": TIME_UNITS,
    "temperature": TEMPERATURE_UNITS,
    "strain": STRAIN_UNITS,
    "stress": STRESS_UNITS,
    "modulus": STRESS_UNITS,
}


# Spellings accepted besides the canonical unit names (compared in lower case).
_UNIT_ALIASES = {
    "time": {"sec": "s"},
    "temperature": {"°c": "degC", "deg c": "degC", "celsius": "degC", "kelvin": "K"},
}


def canonical_unit(path, kind: str, unit: str | None, where: str) -> str:
    """The canonical spelling of ``unit`` for a quantity ``kind``.

    Exact names first; otherwise a case-insensitive match where it is unambiguous (``S``,
    ``degc``, ``MPA``, ``KPA``).  A stress unit written with a lower-case ``m`` (``mpa``,
    ``mPa``) is refused: it reads as millipascal as well as megapascal.
    """
    table = UNITS[kind]
    if unit is None:
        raise InputError(
            path, f"no unit given (write it in brackets, one of {list(table)})", where=where
        )
    if unit in table:
        return unit
    if kind in ("stress", "modulus") and unit[:1] == "m":
        raise InputError(
            path,
            f"ambiguous unit {excerpt(unit)}: milli- or megapascal? Write 'MPa' for "
            "megapascal (or Pa, kPa, GPa)",
            where,
        )
    folded = {name.lower(): name for name in table} | _UNIT_ALIASES.get(kind, {})
    if unit.lower() in folded:
        return folded[unit.lower()]
    raise InputError(path, f"unknown unit {excerpt(unit)}, expected one of {list(table)}", where)


def convert_units(path, kind: str, unit: str | None, values, where: str, rows=None):
    """Values in package units; a value that overflows on conversion raises with its row.

    A float array is converted in place (the readers own their arrays; a large file's
    columns are not copied).
    """
    scale, offset = UNITS[kind][canonical_unit(path, kind, unit, where)]
    out = np.asarray(values, dtype=float)
    if scale != 1.0 or offset != 0.0:
        with np.errstate(over="ignore", invalid="ignore"):
            if out.ndim and out.base is None and out is values:
                out *= scale
                out += offset
            else:
                out = out * scale + offset
    bad = np.flatnonzero(~np.isfinite(out))
    if bad.size:
        row = f"row {rows[bad[0]]}" if rows is not None else where
        raise InputError(path, f"value overflows on conversion from {unit!r}", where=row)
    return out


TWO_PI = 2.0 * math.pi


TABLE_UNITS = {
    "time": {"s": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0},
    "frequency": {"rad/s": 1.0, "hz": TWO_PI, "1/s": TWO_PI},
    "modulus": {"pa": 1e-6, "kpa": 1e-3, "mpa": 1.0, "gpa": 1e3},
    "temperature": {"degc": 0.0, "°c": 0.0, "c": 0.0, "k": -273.15},
    "tan_delta": {"-": 1.0, "": 1.0, "1": 1.0},
}


ROLE_KIND = {
    "time": "time",
    "frequency": "frequency",
    "modulus": "modulus",
    "storage": "modulus",
    "loss": "modulus",
    "complex": "modulus",
    "tan_delta": "tan_delta",
    "temperature": "temperature",
}
