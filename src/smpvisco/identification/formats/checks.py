"""Checks shared by every reader (segments, long tables, frequency sweeps, master curves,
shift factors), run on the data as read, before any rule writes a file.

Each check raises (or returns) :class:`smpvisco.core.errors.InputError` naming the raw file,
the row (file line) or column, and the problem, in the same words whatever the format:

* an axis (time, frequency, temperature of the shift factors) with a repeated value;
* values that are missing, not finite, or outside physical ranges (a modulus above
  1e7 MPa, ten times diamond's, or not positive; a temperature below absolute zero);
* a modulus that jumps by more than three decades between neighbouring rows: a unit change
  inside the file (half the rows in Pa under an MPa header), never relaxation;
* isotherms at the same temperature, and neighbouring isotherms whose moduli do not
  overlap (a sweep scaled by 1e-3 cannot be shifted onto its neighbours);
* a set point far from the measured temperature (wrong set point or wrong file);
* shift factors that do not decrease with temperature.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smpvisco.core.errors import InputError

# A modulus above this (MPa) is no polymer's: ten times diamond's Young's modulus.
MAX_MODULUS_MPA = 1e7
ABSOLUTE_ZERO_C = -273.15
# Neighbouring samples of one relaxation or sweep never differ by more than this many
# decades (a full glass-rubber transition, about 3-4 decades, spans many samples).
MAX_JUMP_DECADES = 3.0
# Neighbouring isotherms on a plateau may miss each other's modulus range by a little (a
# flat sweep per temperature); more than this many decades apart they cannot be shifted.
MAX_GAP_DECADES = 0.1


def check_axis(source, values, rows, what: str, unit: str) -> None:
    """Refuse a repeated value of an axis (first repeat named by its second row)."""
    values = np.asarray(values, dtype=float)
    order = np.argsort(values, kind="stable")
    repeated = np.flatnonzero(np.diff(values[order]) == 0)
    if repeated.size:
        k = repeated[0] + 1
        first, second = sorted((int(rows[order[k - 1]]), int(rows[order[k]])))
        raise InputError(
            source,
            f"{what} {values[order[k]]:.6g} {unit} appears twice (rows {first} and {second})",
            where=f"row {second}",
        )


def check_modulus(source, values, rows, column: str) -> None:
    """Refuse a modulus that is not positive, above :data:`MAX_MODULUS_MPA`, or that jumps
    by more than :data:`MAX_JUMP_DECADES` between neighbouring rows (in file order)."""
    values = np.asarray(values, dtype=float)
    finite = np.isfinite(values)
    bad = np.flatnonzero(finite & (values <= 0))
    if bad.size:
        k = bad[0]
        raise InputError(
            source,
            f"non-positive modulus {values[k]:.4g} MPa in column {column!r}",
            where=f"row {rows[k]}",
        )
    high = np.flatnonzero(finite & (values > MAX_MODULUS_MPA))
    if high.size:
        k = high[0]
        raise InputError(
            source,
            f"modulus {values[k]:.4g} MPa in column {column!r} is out of range (above "
            f"{MAX_MODULUS_MPA:.0e} MPa): wrong unit?",
            where=f"row {rows[k]}",
        )
    check_jumps(source, values, rows, column)


def check_jumps(source, values, rows, column: str) -> None:
    """Refuse a positive quantity (MPa) that jumps by more than :data:`MAX_JUMP_DECADES`
    between neighbouring rows (in the order given; values not positive, not finite or above
    :data:`MAX_MODULUS_MPA` are skipped)."""
    values = np.asarray(values, dtype=float)
    # values out of range are refused as such, by the range checks
    take = np.flatnonzero(np.isfinite(values) & (values > 0) & (values <= MAX_MODULUS_MPA))
    if take.size > 1:
        steps = np.abs(np.diff(np.log10(values[take])))
        jump = np.flatnonzero(steps > MAX_JUMP_DECADES)
        if jump.size:
            k = take[jump[0] + 1]
            factor = values[k] / values[take[jump[0]]]
            raise InputError(
                source,
                f"{column} jumps by a factor {factor:.3g} from the row before: a unit change "
                "inside the file?",
                where=f"row {rows[k]}",
            )


def check_temperature(source, values, rows, column: str) -> None:
    """Refuse a temperature below absolute zero."""
    values = np.asarray(values, dtype=float)
    bad = np.flatnonzero(values < ABSOLUTE_ZERO_C)
    if bad.size:
        k = bad[0]
        raise InputError(
            source,
            f"temperature {values[k]:.6g} degC in column {column!r} is below absolute zero",
            where=f"row {rows[k]}",
        )


def check_setpoint(source, setpoint: float, measured_mean: float, tolerance: float, where: str):
    """Refuse a set point more than ``tolerance`` from the mean measured temperature."""
    if abs(measured_mean - setpoint) > tolerance:
        raise InputError(
            source,
            f"set point {setpoint:.3f} degC but the measured temperature averages "
            f"{measured_mean:.3f} degC ({abs(measured_mean - setpoint):.3f} degC apart, "
            f"tolerance {tolerance} degC): wrong set point or wrong file",
            where=where,
        )


@dataclass(frozen=True)
class Isotherm:
    """What the across-isotherm checks need of one segment or sweep."""

    source: str
    label: str
    temperature_C: float
    modulus_min_MPa: float
    modulus_max_MPa: float


def _gap_decades(a: Isotherm, b: Isotherm) -> float:
    """Decades between the modulus ranges of a and b (<= 0 where they overlap)."""
    low = max(a.modulus_min_MPa, b.modulus_min_MPa)
    high = min(a.modulus_max_MPa, b.modulus_max_MPa)
    return float(np.log10(low / high))


def check_isotherms(isotherms, tolerance_C: float, what: str = "segment") -> list[InputError]:
    """Problems across isotherms sorted by temperature, one per file.

    Two isotherms within ``tolerance_C`` are at the same temperature.  Neighbours whose
    modulus ranges are more than :data:`MAX_GAP_DECADES` apart break the chain that
    horizontal shifting needs; an isotherm with a break on both sides is the one out of
    place (a sweep scaled by 1e-3), a single break names both files.
    """
    ordered = sorted(isotherms, key=lambda i: i.temperature_C)
    errors: dict[str, InputError] = {}
    pairs = list(zip(ordered[:-1], ordered[1:], strict=True))
    for a, b in pairs:
        if b.temperature_C - a.temperature_C < tolerance_C:
            errors.setdefault(
                a.source,
                InputError(
                    a.source,
                    f"{what} {a.label!r} at {a.temperature_C:.3f} degC and {what} {b.label!r} "
                    f"of {b.source} at {b.temperature_C:.3f} degC are at the same temperature "
                    f"(within {tolerance_C} degC)",
                ),
            )
    if errors:
        return list(errors.values())
    breaks = [_gap_decades(a, b) > MAX_GAP_DECADES for a, b in pairs]

    def describe(i: Isotherm) -> str:
        return (
            f"{what} {i.label!r} at {i.temperature_C:.2f} degC, modulus "
            f"{i.modulus_min_MPa:.4g}..{i.modulus_max_MPa:.4g} MPa"
        )

    k = 0
    while k < len(breaks):
        if not breaks[k]:
            k += 1
            continue
        if k + 1 < len(breaks) and breaks[k + 1]:
            out, others = ordered[k + 1], (ordered[k], ordered[k + 2])
            k += 2
        else:
            out, others = ordered[k], (ordered[k + 1],)
            k += 1
        errors[out.source] = InputError(
            out.source,
            f"{describe(out)}, does not overlap its neighbour"
            + ("s" if len(others) > 1 else "")
            + " ("
            + "; ".join(describe(o) for o in others)
            + "): a scale or unit error? Shifting needs an overlap",
        )
    return list(errors.values())


def check_shift_factors(source, temperature_C, log10_aT, rows) -> None:
    """Refuse shift factors that do not decrease strictly with temperature (row named)."""
    T = np.asarray(temperature_C, dtype=float)
    log_a = np.asarray(log10_aT, dtype=float)
    check_axis(source, T, rows, "temperature", "degC")
    order = np.argsort(T)
    a = log_a[order]
    rising = np.flatnonzero(np.diff(a) >= 0)
    if rising.size:
        i = int(rising[0])
        # the point out of line: the one whose removal leaves its neighbours decreasing
        blame = i if i > 0 and a[i - 1] > a[i + 1] else i + 1
        other = i + 1 if blame == i else i
        k, j = order[blame], order[other]
        raise InputError(
            source,
            f"log10 aT = {log_a[k]:.4g} at {T[k]:.4g} degC is out of line with "
            f"{log_a[j]:.4g} at {T[j]:.4g} degC (rows {rows[k]} and {rows[j]}): shift "
            "factors decrease with temperature",
            where=f"row {rows[k]}",
        )


def raise_collected(errors) -> None:
    """Raise the problems found, one line per file: the first leads the message (its first
    line names a file and a place), the others follow one per line, as the segment
    reader lists them."""
    if not errors:
        return
    first = errors[0]
    if len(errors) == 1:
        raise first
    listing = "\n  ".join(str(e) for e in errors[1:])
    raise InputError(
        first.source,
        f"{first.problem} [1 of {len(errors)} problems; the others:\n  {listing}]",
        where=first.where,
    )
