"""Unit spellings and conversions to the package units (s, degC, strain fraction, MPa, rad/s).

One table for every reader (segment CSVs, long tables, temperature sweeps, frequency sweeps,
master curves, shift factors): :data:`UNITS` gives ``value * scale + offset`` per canonical
name, and :func:`canonical_unit` the one rule of spelling: the exact name, else a
case-insensitive match where it is unambiguous (``S``, ``degc``, ``MPA``, ``HZ``), else a
common alias (``°C``, ``ºC``, ``deg C``, ``C``, ``sec``; brackets around a unit are taken
off). A modulus unit written with a lower-case ``m`` (``mPa``, ``mpa``) is refused
everywhere: it reads as millipascal as well as megapascal, a factor 1e9.
"""

from __future__ import annotations

import math

import numpy as np

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.table import excerpt

TWO_PI = 2.0 * math.pi

# Unit conversions to the package units: value_internal = value * scale + offset.
TIME_UNITS = {"s": (1.0, 0.0), "ms": (1e-3, 0.0), "min": (60.0, 0.0), "h": (3600.0, 0.0)}
TEMPERATURE_UNITS = {"degC": (1.0, 0.0), "K": (1.0, -273.15)}
STRAIN_UNITS = {"%": (0.01, 0.0), "-": (1.0, 0.0)}
STRESS_UNITS = {"Pa": (1e-6, 0.0), "kPa": (1e-3, 0.0), "MPa": (1.0, 0.0), "GPa": (1e3, 0.0)}
# 1/s is read as cycles per second, as instrument software writes it for f
FREQUENCY_UNITS = {"rad/s": (1.0, 0.0), "Hz": (TWO_PI, 0.0), "1/s": (TWO_PI, 0.0)}
RATIO_UNITS = {"-": (1.0, 0.0)}


UNITS = {
    "time": TIME_UNITS,
    "temperature": TEMPERATURE_UNITS,
    "strain": STRAIN_UNITS,
    "stress": STRESS_UNITS,
    "modulus": STRESS_UNITS,
    "frequency": FREQUENCY_UNITS,
    "tan_delta": RATIO_UNITS,
}


# Spellings accepted besides the canonical unit names (compared in lower case).
_UNIT_ALIASES = {
    "time": {"sec": "s"},
    "temperature": {
        "°c": "degC",
        "ºc": "degC",  # the ordinal indicator, typed for a degree sign
        "° c": "degC",
        "deg c": "degC",
        "deg. c": "degC",
        "c": "degC",
        "celsius": "degC",
        "kelvin": "K",
    },
    "tan_delta": {"": "-", "1": "-"},
}

# The kind of unit of each column role of the instrument tables.
ROLE_KIND = {
    "time": "time",
    "frequency": "frequency",
    "modulus": "modulus",
    "storage": "modulus",
    "loss": "modulus",
    "complex": "modulus",
    "tan_delta": "tan_delta",
    "temperature": "temperature",
    "setpoint": "temperature",
}


def _bare(unit: str) -> str:
    unit = unit.strip()
    if len(unit) >= 2 and unit[0] + unit[-1] in ("[]", "()"):
        unit = unit[1:-1].strip()
    return unit


def canonical_unit(path, kind: str, unit: str | None, where: str) -> str:
    """The canonical spelling of ``unit`` for a quantity ``kind``.

    Exact names first; otherwise a case-insensitive match where it is unambiguous (``S``,
    ``degc``, ``MPA``, ``KPA``) or an alias.  A stress unit written with a lower-case ``m``
    (``mpa``, ``mPa``) is refused: it reads as millipascal as well as megapascal.
    """
    table = UNITS[kind]
    if unit is not None:
        unit = _bare(unit)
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
