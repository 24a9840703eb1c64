"""Ingest of raw isothermal DMA stress-relaxation segments (paper Sec. 2.1.1).

Two input formats are read:

- segment CSVs (``# format: smpvisco-dma-segment/1``), one file per isothermal segment, with
  ``#`` metadata lines ``key [unit]: value`` and the columns ``time``, ``temperature``,
  ``strain``, ``stress``, each with its unit in brackets (time s|min, temperature degC|K,
  strain %|-, stress Pa|kPa|MPa|GPa);
- a long-format table as other DMA tools export it: time, modulus, temperature and a
  set/segment id per row (column names and units configurable).

Everything is converted to the package units (s, degC, strain as a fraction, MPa) and
validated before anything is returned; every problem raises
:class:`smpvisco.core.errors.InputError` naming the file, the row (1-based line number in the
file, header and comment lines counted, as a text editor shows it) or column, and the
problem.

Processing of one segment
-------------------------
Time origin: the start of the strain rise.  The strain of a real step rises linearly from 0
to eps0 over a finite rise time t_r; t_r and the origin are detected by a straight-line fit
through the samples inside the rise (5..95 % of the hold strain), or t_r is taken from the
``rise_time`` metadata when present.

Modulus: E = sigma / eps0, eps0 = median strain after the rise (the hold strain).

Rise correction.  By Boltzmann superposition, for a linear rise
eps(s) = eps0 s / t_r on 0 <= s <= t_r the stress after the rise is::

    sigma(t) / eps0 = (1 / t_r) integral_{t - t_r}^{t} E(u) du           (t >= t_r)
                    = E(t - t_r / 2) + (t_r^2 / 24) E''(xi),   xi in (t - t_r, t)

(the midpoint rule for the window average).  Using E(t) instead of E(t - t_r/2) would be a
*first*-order error, relative size |dlnE/dlnt| t_r / (2 t) (about 5 % at t = 10 t_r for a
slope of -1); with the half-rise shift the error is second order: for a power law
E ~ t^-n it is n (n + 1) / 24 (t_r / t)^2, below 1e-3 for n <= 1 and t >= 10 t_r.  For a
single exponential E = E_1 exp(-t / tau) the exact ratio is sinh(x) / x with
x = t_r / (2 tau); its worst case over tau, weighted by the decay exp(-(t - t_r/2)/tau)
that the same term has by then, is 0.0226 E_1 / (t / t_r - 1/2)^2, i.e. 2.5e-4 E_1 at
t = 10 t_r.  Hence: drop t < trim_rise_times * t_r (default 10) and report the remaining
samples at t - t_r / 2.

Log-uniform resampling.  Bins with edges at 10^(k / points_per_decade); within each bin
the mean of log10 t and the mean of log10 E (geometric means, exact for a power law, which
is linear in log-log) are one resampled point.  Averaging n raw samples reduces the noise
by sqrt(n).  The per-sample noise of log10 E is estimated from the scatter about a straight
line fitted in log-log within each bin holding >= 3 samples (pooled over the bins,
n - 2 degrees of freedom each); the report gives it and the implied RMS noise of the
resampled points.

Segment temperature: the mean of its readings; every reading must lie within
``temperature_tolerance`` of the segment median (else the file holds more than one
temperature).  Across segments: no two at the same temperature (within the tolerance),
and neighbours sorted by temperature must have overlapping modulus ranges (otherwise
horizontal shifting between them is impossible).
"""

from __future__ import annotations

import io
import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError

SEGMENT_FORMAT = "smpvisco-dma-segment/1"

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
SEGMENT_COLUMNS = ("time", "temperature", "strain", "stress")
LONG_ROLES = ("time", "modulus", "temperature", "segment")

# Metadata keys that carry a physical quantity: (kind of unit, name in RawSegment.metadata).
_NUMERIC_METADATA = {
    "temperature_setpoint": ("temperature", "temperature_setpoint_C"),
    "strain_step": ("strain", "strain_step"),
    "rise_time": ("time", "rise_time_s"),
    "hold_time": ("time", "hold_time_s"),
}

# Samples between these fractions of the hold strain are taken to lie on the linear rise;
# the margins keep the corners of the ramp (and strain noise near 0 and eps0) out of the fit.
_RAMP_LOW, _RAMP_HIGH = 0.05, 0.95

_HEADER_CELL = re.compile(r"^\s*(?P<name>[^\[\]]*?)\s*(?:\[(?P<unit>[^\[\]]*)\])?\s*$")
_METADATA = re.compile(
    r"^#\s*(?P<key>[^:\[\]]+?)\s*(?:\[(?P<unit>[^\]]*)\])?\s*:\s*(?P<value>.*?)\s*$"
)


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


@dataclass(frozen=True)
class IngestOptions:
    """Options of :func:`load_dataset` (the ``ingest`` config section, plus file lookup)."""

    trim_rise_times: float = 10.0
    min_time_s: float = 0.0
    points_per_decade: int = 20
    min_points: int = 10
    temperature_tolerance_C: float = 1.0
    pattern: str = "*.csv"
    long_columns: Mapping | None = None
    long_units: Mapping | None = None
    delimiter: str = ","

    # Keys of the dataset config section that are not ingest options; accepted and ignored
    # so a caller may pass the merged dataset + ingest sections.
    _IGNORED = ("name", "format", "path", "temperature_sweep")
    _ALIASES = {"temperature_tolerance": "temperature_tolerance_C"}

    @classmethod
    def from_mapping(cls, options: Mapping | IngestOptions | None) -> IngestOptions:
        if options is None:
            return cls()
        if isinstance(options, IngestOptions):
            return options
        known = {f for f in cls.__dataclass_fields__}
        kwargs = {}
        for key, value in options.items():
            key = cls._ALIASES.get(key, key)
            if key in cls._IGNORED:
                continue
            if key not in known:
                raise InputError("ingest options", f"unknown option {key!r}", where=key)
            kwargs[key] = value
        return cls(**kwargs)


# --------------------------------------------------------------------------- file parsing


def _read_lines(path: Path) -> list[str]:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(path, "no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, f"cannot read file: {exc}") from None
    return text.splitlines()


def _split_file(path: Path, lines: list[str]):
    """Leading '#' lines -> metadata lines; first other non-blank line -> header.

    Returns (metadata lines as (line number, text), header line number, header text,
    data line numbers, data texts).  Blank lines and later '#' lines are skipped but keep
    their place in the numbering.
    """
    header_at = None
    comments = []
    for i, line in enumerate(lines):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            comments.append((i + 1, stripped))
            continue
        header_at = i
        break
    if header_at is None:
        raise InputError(path, "empty file: no header line and no data")
    data = [
        (i, line)
        for i, line in enumerate(lines[header_at + 1 :], start=header_at + 2)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    numbers = np.array([i for i, _ in data], dtype=np.int64)
    texts = [line for _, line in data]
    if not texts:
        raise InputError(path, "no data rows after the header", where=f"row {header_at + 1}")
    return comments, header_at + 1, lines[header_at], numbers, texts


def _parse_header(path: Path, header: str, delimiter: str, header_row: int):
    names, units = [], []
    for k, cell in enumerate(header.split(delimiter)):
        cell = cell.strip().strip('"').strip("'")
        match = _HEADER_CELL.match(cell)
        if match is None or not match["name"]:
            raise InputError(
                path,
                f"cannot read header cell {cell!r} (expected 'name [unit]')",
                where=f"row {header_row}, column {k + 1}",
            )
        names.append(match["name"].strip().lower())
        units.append(match["unit"].strip() if match["unit"] is not None else None)
    seen = set()
    for name in names:
        if name in seen:
            raise InputError(path, "duplicate column", where=f"column {name!r}")
        seen.add(name)
    return names, units


def _parse_numbers(
    path: Path, numbers: np.ndarray, texts: list[str], names, delimiter, wanted: Iterable[str]
) -> dict[str, np.ndarray]:
    """Cells of the wanted columns as floats; the first bad cell raises with its row."""
    n_fields = len(names)
    text = "\n".join(texts)
    try:  # fast path: a clean numeric table parses in C
        fast = pd.read_csv(
            io.StringIO(text),
            header=None,
            names=list(range(n_fields)),
            sep=delimiter,
            dtype=float,
            engine="c",
            usecols=[names.index(n) for n in wanted],
        )
        if len(fast) == len(texts) and np.all(np.isfinite(fast.to_numpy())):
            counts = np.char.count(np.array(texts), delimiter) + 1
            if np.all(counts == n_fields):
                return {n: fast[names.index(n)].to_numpy(dtype=float) for n in wanted}
    except (ValueError, pd.errors.ParserError):
        pass
    # Slow path: locate the first bad row and cell for the message.
    counts = np.char.count(np.array(texts), delimiter) + 1
    wrong = np.flatnonzero(counts != n_fields)
    if wrong.size:
        k = wrong[0]
        raise InputError(
            path,
            f"{counts[k]} fields where the header has {n_fields}",
            where=f"row {numbers[k]}",
        )
    table = pd.read_csv(
        io.StringIO(text),
        header=None,
        names=list(range(n_fields)),
        sep=delimiter,
        dtype=str,
        na_filter=False,
        engine="c",
        quoting=3,
    )
    out, first_bad = {}, None
    for name in wanted:
        raw = table[names.index(name)].str.strip().str.strip('"')
        values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size and (first_bad is None or bad[0] < first_bad[0]):
            first_bad = (bad[0], name, raw.iloc[bad[0]])
        out[name] = values
    if first_bad is not None:
        k, name, cell = first_bad
        raise InputError(
            path,
            f"non-numeric or missing value {cell!r} in column {name!r}",
            where=f"row {numbers[k]}",
        )
    return out


def _convert(path, kind: str, unit: str | None, values, where: str):
    table = UNITS[kind]
    if unit is None:
        raise InputError(
            path, f"no unit given (write it in brackets, one of {list(table)})", where=where
        )
    if unit not in table:
        raise InputError(path, f"unknown unit {unit!r}, expected one of {list(table)}", where)
    scale, offset = table[unit]
    return np.asarray(values, dtype=float) * scale + offset


def _check_increasing(path, time, rows, what="time", unit="s"):
    step = np.diff(time)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        k = bad[0] + 1
        raise InputError(
            path,
            f"{what} not strictly increasing ({time[k - 1]:.6g} {unit}, then {time[k]:.6g} {unit})",
            where=f"row {rows[k]}",
        )


def _parse_metadata(path: Path, comments) -> dict:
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
                    path, f"metadata {key!r}: {value!r} is not a number", where=f"row {lineno}"
                ) from None
            meta[name] = float(_convert(path, kind, unit, number, f"row {lineno}"))
        else:
            meta[key] = value if unit is None else f"{value} [{unit}]"
    return meta


def _segment_label(value):
    """Integer labels stay integers (segment 1, 2, ...); anything else is a string."""
    try:
        as_float = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isfinite(as_float) and as_float == int(as_float):
        return int(as_float)
    return str(value)


# --------------------------------------------------------------------------- readers


def _detect_rise(path, time, strain, rows, metadata_rise):
    """Time origin (start of the rise), rise time and how they were found.

    The rise samples (5..95 % of the hold strain, before the strain first reaches 95 %) are
    fitted with a straight line eps / eps_hold = (t - t0) / t_r.
    """
    eps_ref = float(np.median(strain[time.size // 2 :]))
    if eps_ref == 0.0:
        raise InputError(path, "the hold strain is zero: no strain step", where="column 'strain'")
    fraction = strain / eps_ref
    end = int(np.argmax(fraction >= _RAMP_HIGH))
    in_ramp = np.flatnonzero(fraction[:end] > _RAMP_LOW)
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


def read_segment_csv(path) -> RawSegment:
    """Read one segment CSV (format ``smpvisco-dma-segment/1``) into package units."""
    path = Path(path)
    lines = _read_lines(path)
    comments, header_row, header, numbers, texts = _split_file(path, lines)
    metadata = _parse_metadata(path, comments)
    fmt = metadata.get("format")
    if fmt is not None and fmt != SEGMENT_FORMAT:
        raise InputError(path, f"format {fmt!r} is not {SEGMENT_FORMAT!r}", where="metadata")
    names, units = _parse_header(path, header, ",", header_row)
    for name in names:
        if name not in SEGMENT_COLUMNS:
            raise InputError(
                path, f"unknown column (expected {list(SEGMENT_COLUMNS)})", where=f"column {name!r}"
            )
    for name in SEGMENT_COLUMNS:
        if name not in names:
            raise InputError(path, "missing column", where=f"column {name!r}")
    # Units are checked before the cells, so a wrong header is reported as such.
    unit_of = dict(zip(names, units, strict=True))
    for name in SEGMENT_COLUMNS:
        _convert(path, name, unit_of[name], 0.0, f"column {name!r}")
    cells = _parse_numbers(path, numbers, texts, names, ",", SEGMENT_COLUMNS)
    values = {n: _convert(path, n, unit_of[n], cells[n], f"column {n!r}") for n in cells}
    time = values["time"]
    _check_increasing(path, time, numbers)
    t0, t_rise, rise_source, detected, method = _detect_rise(
        path, time, values["strain"], numbers, metadata.get("rise_time_s")
    )
    if not t_rise >= 0:
        raise InputError(path, f"rise time {t_rise!r} s is negative", where="metadata")
    segment = _segment_label(metadata["segment"]) if "segment" in metadata else path.stem
    return RawSegment(
        source=str(path),
        segment=segment,
        time_s=time - t0,
        temperature_C=values["temperature"],
        rows=numbers,
        stress_MPa=values["stress"],
        strain=values["strain"],
        rise_time_s=t_rise,
        rise_time_source=rise_source,
        rise_time_detected_s=detected,
        time_origin_s=t0,
        time_origin_method=method,
        metadata=metadata,
    )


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
    monotonic and the storage modulus positive (rows named otherwise).
    """
    path = Path(path)
    comments, header_row, header, numbers, texts = _split_file(path, _read_lines(path))
    fmt = _parse_metadata(path, comments).get("format")
    if fmt is not None and fmt != SWEEP_FORMAT:
        raise InputError(path, f"format {fmt!r} is not {SWEEP_FORMAT!r}", where="metadata")
    names, units = _parse_header(path, header, ",", header_row)
    for name in SWEEP_COLUMNS:
        if name not in names:
            raise InputError(path, "missing column", where=f"column {name!r}")
    unit_of = dict(zip(names, units, strict=True))
    cells = _parse_numbers(path, numbers, texts, names, ",", SWEEP_COLUMNS)
    values = {
        name: cells[name]
        if kind is None
        else _convert(path, kind, unit_of[name], cells[name], f"column {name!r}")
        for name, kind in SWEEP_COLUMNS.items()
    }
    _check_increasing(path, values["temperature"], numbers, what="temperature", unit="degC")
    bad = np.flatnonzero(values["storage_modulus"] <= 0)
    if bad.size:
        raise InputError(path, "storage modulus must be positive", where=f"row {numbers[bad[0]]}")
    return pd.DataFrame(
        {
            "temperature_C": values["temperature"],
            "storage_MPa": values["storage_modulus"],
            "loss_MPa": values["loss_modulus"],
            "tan_delta": values["tan_delta"],
        }
    )


def read_long_table(
    path, columns: Mapping | None = None, units: Mapping | None = None, delimiter: str = ","
) -> list[RawSegment]:
    """Read a long-format table (time, modulus, temperature, segment id per row).

    ``columns`` maps the roles ``time``, ``modulus``, ``temperature``, ``segment`` to the
    header names (case-insensitive, without the bracketed unit); defaults are the role
    names.  ``units`` gives a unit per role when the header has none; a unit in both
    places must agree.  Extra columns are ignored (other tools export many).  Rows of a
    segment need not be contiguous; within a segment time must increase strictly.
    """
    path = Path(path)
    columns = {role: role for role in LONG_ROLES} | {k: str(v) for k, v in (columns or {}).items()}
    units = dict(units or {})
    for role in list(columns) + list(units):
        if role not in LONG_ROLES:
            raise InputError(path, f"unknown column role {role!r}, expected {list(LONG_ROLES)}")
    lines = _read_lines(path)
    comments, header_row, header, numbers, texts = _split_file(path, lines)
    names, header_units = _parse_header(path, header, delimiter, header_row)
    wanted = {role: columns[role].strip().lower() for role in LONG_ROLES}
    for role, name in wanted.items():
        if name not in names:
            raise InputError(path, f"missing column (the {role} column)", where=f"column {name!r}")
    unit_for = {}
    for role in ("time", "modulus", "temperature"):
        name = wanted[role]
        in_header, given = header_units[names.index(name)], units.get(role)
        if in_header is not None and given is not None and in_header != given:
            raise InputError(
                path, f"unit {in_header!r} in the header but {given!r} given", f"column {name!r}"
            )
        unit_for[role] = in_header if in_header is not None else given
        _convert(
            path, "modulus" if role == "modulus" else role, unit_for[role], 0.0, f"column {name!r}"
        )
    numeric = [wanted["time"], wanted["modulus"], wanted["temperature"]]
    cells = _parse_numbers(path, numbers, texts, names, delimiter, numeric)
    time = _convert(path, "time", unit_for["time"], cells[wanted["time"]], "")
    modulus = _convert(path, "modulus", unit_for["modulus"], cells[wanted["modulus"]], "")
    temperature = _convert(
        path, "temperature", unit_for["temperature"], cells[wanted["temperature"]], ""
    )
    table = pd.read_csv(
        io.StringIO("\n".join(texts)),
        header=None,
        names=list(range(len(names))),
        sep=delimiter,
        dtype=str,
        na_filter=False,
        engine="c",
        quoting=3,
    )
    ids = table[names.index(wanted["segment"])].str.strip().str.strip('"').to_numpy()
    empty = np.flatnonzero(ids == "")
    if empty.size:
        raise InputError(path, "missing segment id", where=f"row {numbers[empty[0]]}")
    codes, labels = pd.factorize(ids)
    segments = []
    for code, label in enumerate(labels):
        take = np.flatnonzero(codes == code)
        _check_increasing(path, time[take], numbers[take], what=f"time of segment {label!r}")
        segments.append(
            RawSegment(
                source=str(path),
                segment=_segment_label(label),
                time_s=time[take],
                temperature_C=temperature[take],
                rows=numbers[take],
                modulus_MPa=modulus[take],
                metadata={"segment_id": str(label)},
            )
        )
    return segments


# --------------------------------------------------------------------------- processing


def log_resample(time_s, modulus_MPa, points_per_decade: int):
    """Geometric-mean resampling on log-uniform bins (edges 10^(k / points_per_decade)).

    Returns (time_s, modulus_MPa, counts, noise), with ``noise`` the pooled per-sample
    standard deviation of log10 E about a straight line within each bin of >= 3 samples
    (NaN if there is no such bin).
    """
    x = np.log10(np.asarray(time_s, dtype=float))
    y = np.log10(np.asarray(modulus_MPa, dtype=float))
    # The 1e-9 guards samples that sit exactly on an edge against log10 round-off.
    bins = np.floor(x * points_per_decade + 1e-9).astype(np.int64)
    _, inverse, counts = np.unique(bins, return_inverse=True, return_counts=True)
    x_mean = np.bincount(inverse, weights=x) / counts
    y_mean = np.bincount(inverse, weights=y) / counts
    dx, dy = x - x_mean[inverse], y - y_mean[inverse]
    sxx = np.bincount(inverse, weights=dx * dx)
    sxy = np.bincount(inverse, weights=dx * dy)
    syy = np.bincount(inverse, weights=dy * dy)
    usable = (counts >= 3) & (sxx > 0)
    ssr = syy[usable] - sxy[usable] ** 2 / sxx[usable]
    dof = np.sum(counts[usable] - 2)
    noise = math.sqrt(max(float(np.sum(ssr)), 0.0) / dof) if dof > 0 else float("nan")
    return 10.0**x_mean, 10.0**y_mean, counts, noise


def _prepare_one(seg: RawSegment, opts: IngestOptions):
    """Trim, correct, resample one segment; returns (time, modulus, report entry)."""
    src = seg.source
    T = seg.temperature_C
    median_T = float(np.median(T))
    deviation = np.abs(T - median_T)
    k = int(np.argmax(deviation))
    if deviation[k] > opts.temperature_tolerance_C:
        raise InputError(
            src,
            f"temperature {T[k]:.3f} degC is {deviation[k]:.3f} degC from the segment median "
            f"{median_T:.3f} degC (tolerance {opts.temperature_tolerance_C} degC): more than "
            "one temperature in this segment",
            where=f"row {seg.rows[k]}",
        )
    t = seg.time_s
    t_rise = seg.rise_time_s or 0.0
    hold_strain = None
    if seg.modulus_MPa is None:
        in_hold = t >= t_rise
        if not np.any(in_hold):
            raise InputError(src, "no samples after the strain rise", where="column 'time'")
        hold_strain = float(np.median(seg.strain[in_hold]))
        if hold_strain == 0.0:
            raise InputError(src, "the hold strain is zero", where="column 'strain'")
        modulus = seg.stress_MPa / hold_strain
    else:
        modulus = seg.modulus_MPa
    t_keep = max(opts.trim_rise_times * t_rise, opts.min_time_s)
    t_corrected = t - 0.5 * t_rise
    keep = (t >= t_keep) & (t_corrected > 0)
    hold = t >= t_rise if seg.modulus_MPa is None else keep
    bad = np.flatnonzero(hold & ~(modulus > 0))
    if bad.size:
        k = bad[0]
        raise InputError(
            src,
            f"non-positive modulus {modulus[k]:.4g} MPa in the hold",
            where=f"row {seg.rows[k]}",
        )
    n_kept = int(np.count_nonzero(keep))
    if n_kept:
        time_r, modulus_r, counts, noise = log_resample(
            t_corrected[keep], modulus[keep], opts.points_per_decade
        )
    else:
        time_r = modulus_r = counts = np.empty(0)
        noise = float("nan")
    if time_r.size < opts.min_points:
        raise InputError(
            src,
            f"only {time_r.size} resampled points ({n_kept} samples) remain after trimming "
            f"t < {t_keep:.4g} s; at least {opts.min_points} are needed",
        )
    entry = {
        "segment": seg.segment,
        "file": src,
        "n_raw": int(t.size),
        "n_kept": n_kept,
        "n_resampled": int(time_r.size),
        "temperature_mean_C": float(np.mean(T)),
        "temperature_sd_C": float(np.std(T, ddof=1)) if T.size > 1 else 0.0,
        "temperature_setpoint_C": seg.metadata.get("temperature_setpoint_C"),
        "rise_time_s": seg.rise_time_s,
        "rise_time_source": seg.rise_time_source,
        "rise_time_detected_s": seg.rise_time_detected_s,
        "time_origin_s": seg.time_origin_s,
        "time_origin_method": seg.time_origin_method,
        "hold_strain": hold_strain,
        "strain_step_metadata": seg.metadata.get("strain_step"),
        "trim_time_s": t_keep,
        "noise_log10E_sample": None if math.isnan(noise) else noise,
        "noise_log10E_resampled": (
            None if math.isnan(noise) else noise * math.sqrt(float(np.mean(1.0 / counts)))
        ),
        "time_min_s": float(time_r[0]),
        "time_max_s": float(time_r[-1]),
        "modulus_min_MPa": float(np.min(modulus_r)),
        "modulus_max_MPa": float(np.max(modulus_r)),
    }
    entry["_counts"] = counts
    return time_r, modulus_r, entry


def _raise_collected(errors: list[InputError], source) -> None:
    if len(errors) == 1:
        raise errors[0]
    if errors:
        listing = "\n  ".join(str(e) for e in errors)
        raise InputError(source, f"{len(errors)} problems:\n  {listing}")


def _check_across(entries: list[dict], tolerance: float) -> list[InputError]:
    """Distinct temperatures and overlapping modulus ranges of neighbours (sorted by T)."""
    errors = []
    ordered = sorted(entries, key=lambda e: e["temperature_mean_C"])
    for a, b in zip(ordered[:-1], ordered[1:], strict=True):
        Ta, Tb = a["temperature_mean_C"], b["temperature_mean_C"]
        if Tb - Ta < tolerance:
            errors.append(
                InputError(
                    a["file"],
                    f"segment {a['segment']!r} at {Ta:.3f} degC and segment {b['segment']!r} of "
                    f"{b['file']} at {Tb:.3f} degC are at the same temperature (within "
                    f"{tolerance} degC)",
                )
            )
            continue
        low = max(a["modulus_min_MPa"], b["modulus_min_MPa"])
        high = min(a["modulus_max_MPa"], b["modulus_max_MPa"])
        if not low < high:
            errors.append(
                InputError(
                    a["file"],
                    f"modulus range {a['modulus_min_MPa']:.4g}..{a['modulus_max_MPa']:.4g} MPa at "
                    f"{Ta:.2f} degC does not overlap the range {b['modulus_min_MPa']:.4g}.."
                    f"{b['modulus_max_MPa']:.4g} MPa of its neighbour {b['file']} at {Tb:.2f} "
                    "degC: horizontal shifting between them is impossible",
                )
            )
    return errors


def prepare_segments(
    raw_segments,
    trim_rise_times: float = 10.0,
    min_time_s: float = 0.0,
    points_per_decade: int = 20,
    min_points: int = 10,
    temperature_tolerance: float = 1.0,
):
    """Validate, trim, correct for the finite rise and log-resample the segments.

    Returns ``(frame, report)``: the long table ``segment, temperature_C, time_s,
    modulus_MPa, n_samples`` (segments by ascending temperature, time ascending within each) and a
    JSON-ready report with one entry per segment (same order).  All segments are checked
    before anything is returned; several problems are raised together.
    """
    opts = IngestOptions(
        trim_rise_times=float(trim_rise_times),
        min_time_s=float(min_time_s),
        points_per_decade=int(points_per_decade),
        min_points=int(min_points),
        temperature_tolerance_C=float(temperature_tolerance),
    )
    _check_options(opts)
    raw_segments = list(raw_segments)
    if not raw_segments:
        raise InputError("segments", "no segments to prepare")
    if opts.trim_rise_times < 1 and any((seg.rise_time_s or 0.0) > 0 for seg in raw_segments):
        raise InputError(
            "ingest options",
            f"trim_rise_times = {opts.trim_rise_times} < 1 keeps samples inside the strain rise",
            where="trim_rise_times",
        )
    errors, prepared = [], []
    for seg in raw_segments:
        try:
            prepared.append(_prepare_one(seg, opts))
        except InputError as exc:
            errors.append(exc)
    _raise_collected(errors, "segments")
    entries = [p[2] for p in prepared]
    _raise_collected(_check_across(entries, opts.temperature_tolerance_C), "segments")

    labels = [e["segment"] for e in entries]
    if len({type(x) for x in labels}) > 1:  # mixed int / str labels: keep one column type
        labels = [str(x) for x in labels]
        for e, label in zip(entries, labels, strict=True):
            e["segment"] = label
    order = np.argsort([e["temperature_mean_C"] for e in entries], kind="stable")
    frames = []
    for i in order:
        time_r, modulus_r, entry = prepared[i]
        frames.append(
            pd.DataFrame(
                {
                    "segment": [labels[i]] * time_r.size,
                    "temperature_C": np.full(time_r.size, entry["temperature_mean_C"]),
                    "time_s": time_r,
                    "modulus_MPa": modulus_r,
                    # raw samples behind each resampled point: its noise is the file's
                    # per-sample noise / sqrt(n_samples) (the bootstrap draws from it)
                    "n_samples": entry.pop("_counts").astype(np.int64),
                }
            )
        )
    frame = pd.concat(frames, ignore_index=True)
    report = {
        "n_segments": len(entries),
        "options": {
            k: v
            for k, v in asdict(opts).items()
            if k
            in (
                "trim_rise_times",
                "min_time_s",
                "points_per_decade",
                "min_points",
                "temperature_tolerance_C",
            )
        },
        "temperature_range_C": [
            float(frame["temperature_C"].min()),
            float(frame["temperature_C"].max()),
        ],
        "warnings": _warnings(entries),
        "segments": [entries[i] for i in order],
    }
    return frame, report


def _warnings(entries) -> list[str]:
    """Inconsistencies that do not invalidate the data but deserve a look."""
    out = []
    for e in entries:
        meta, detected = e["rise_time_s"], e["rise_time_detected_s"]
        if e["rise_time_source"] == "metadata" and detected is not None and meta > 0:
            if abs(detected - meta) > 0.2 * meta:
                out.append(
                    f"{e['file']}: rise time {meta:.4g} s in the metadata but "
                    f"{detected:.4g} s from the strain samples"
                )
        step, hold = e["strain_step_metadata"], e["hold_strain"]
        if step is not None and hold is not None and abs(hold - step) > 0.05 * abs(step):
            out.append(
                f"{e['file']}: hold strain {hold:.4g} differs from the strain_step "
                f"metadata {step:.4g}"
            )
    return out


def _check_options(opts: IngestOptions) -> None:
    checks = [
        ("trim_rise_times", opts.trim_rise_times >= 0),
        ("min_time_s", opts.min_time_s >= 0),
        ("points_per_decade", opts.points_per_decade >= 1),
        ("min_points", opts.min_points >= 1),
        ("temperature_tolerance_C", opts.temperature_tolerance_C > 0),
    ]
    for key, ok in checks:
        if not ok:
            raise InputError("ingest options", f"invalid value {getattr(opts, key)!r}", where=key)


def _resolve_files(paths_or_dir, pattern: str) -> list[Path]:
    if isinstance(paths_or_dir, str | Path):
        root = Path(paths_or_dir)
        if root.is_dir():
            files = sorted(p for p in root.glob(pattern) if p.is_file())
            if not files:
                raise InputError(root, f"no files matching {pattern!r}")
            return files
        if not root.exists():
            raise InputError(root, "no such file or directory")
        return [root]
    files = [Path(p) for p in paths_or_dir]
    if not files:
        raise InputError("dataset", "no files given")
    return files


def load_dataset(paths_or_dir, format: str = "segments", options=None):
    """Read and validate ALL files of a dataset, then prepare the segments.

    ``paths_or_dir``: a folder (files matching ``options['pattern']``), one file, or a list
    of files.  ``format``: ``"segments"`` (one segment CSV per file) or ``"long"`` (long
    tables; ``options['long_columns']`` / ``['long_units']`` name the columns and units).
    ``options``: the ``ingest`` config keys (see :class:`IngestOptions`).
    Returns ``(frame, report)`` as :func:`prepare_segments`; raises InputError (all
    problems found, at most one per file) before returning anything.
    """
    opts = IngestOptions.from_mapping(options)
    _check_options(opts)
    if format not in ("segments", "long"):
        raise InputError("dataset", f"unknown format {format!r}, expected 'segments' or 'long'")
    files = _resolve_files(paths_or_dir, opts.pattern)
    raw, errors = [], []
    for path in files:
        try:
            if format == "segments":
                raw.append(read_segment_csv(path))
            else:
                raw.extend(
                    read_long_table(path, opts.long_columns, opts.long_units, opts.delimiter)
                )
        except InputError as exc:
            errors.append(exc)
    _raise_collected(errors, paths_or_dir if isinstance(paths_or_dir, str | Path) else "dataset")
    first_file = {}
    for seg in raw:
        if seg.segment in first_file:
            errors.append(
                InputError(
                    seg.source,
                    f"segment id {seg.segment!r} also used in {first_file[seg.segment]}",
                    where="metadata 'segment'" if format == "segments" else "column 'segment'",
                )
            )
        first_file.setdefault(seg.segment, seg.source)
    _raise_collected(errors, "dataset")
    frame, report = prepare_segments(
        raw,
        opts.trim_rise_times,
        opts.min_time_s,
        opts.points_per_decade,
        opts.min_points,
        opts.temperature_tolerance_C,
    )
    report["format"] = format
    report["files"] = [str(p) for p in files]
    return frame, report
