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
resampled points.  From the same bins' scatter, the report's ``noise_log10E_model`` gives
the noise as the instrument makes it, a part relative to the stress and a part of fixed
size (the force resolution), fitted per file by maximum likelihood
(:mod:`smpvisco.identification.noise_model`): the bootstrap draws from it.

Memory.  A regular file is never held as text: the header is read line by line, the
data are scanned in blocks for blank and comment lines, and the cells are parsed in C
``CHUNK_ROWS`` rows at a time into float64 columns allocated once (a file with blank or
comment lines among the data, or with a bad cell, goes to the line-by-line reader, which
holds the text to name the row).  The resampling is a
streaming reduction (:class:`LogBins`): modulus, trim, half-rise shift and binning run
chunk by chunk, and a bin is reduced from all its samples in order once a later sample
lies beyond it, so every sum is the one over the whole record and the results do not
depend on the chunk size.  What a segment keeps in memory is its four columns and the
row numbers; the medians (hold strain, temperature) partition a copy of one column.
:func:`load_dataset` prepares each file before it reads the next.

Segment temperature: the mean of its readings; every reading must lie within
``temperature_tolerance`` of the segment median (else the file holds more than one
temperature).  Across segments: no two at the same temperature (within the tolerance),
and neighbours sorted by temperature must have overlapping modulus ranges (otherwise
horizontal shifting between them is impossible).
"""

from __future__ import annotations

import codecs
import io
import math
import re
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.noise_model import NoiseModel, fit_noise_model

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
    ignored_columns: tuple = ()  # columns of the file that no role maps to
    time_sorted: bool = False  # the file's rows were not in ascending time


@dataclass(frozen=True)
class IngestOptions:
    """Options of :func:`load_dataset` (the ``ingest`` config section, plus file lookup)."""

    trim_rise_times: float = 10.0
    min_time_s: float = 0.0
    points_per_decade: int = 20
    min_points: int = 10
    temperature_tolerance_C: float = 1.0
    # A furnace set point and the specimen thermocouple differ by a degree or two in a
    # normal test; 5 degC apart means a mislabelled set point or the wrong file.
    setpoint_tolerance_C: float = 5.0
    pattern: str = "*.csv"
    columns: Mapping | None = None  # role -> header name, both formats
    units: Mapping | None = None  # role -> unit where the header has none, both formats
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

# A cell quoted in a message is cut to this many characters: a corrupt export can hold
# megabyte-long cells, and the message must stay one readable line.
_MAX_ECHO = 40


def excerpt(text, limit: int = _MAX_ECHO) -> str:
    """``repr`` of ``text`` cut to ``limit`` characters (with the full length noted)."""
    text = str(text)
    if len(text) <= limit:
        return repr(text)
    return f"{text[:limit]!r}... ({len(text)} characters)"


@dataclass
class _Head:
    """The part of a file before the data: metadata comments and the header line."""

    comments: list  # (1-based line number, stripped text)
    header_row: int
    header: str
    body_offset: int  # byte offset of the first line after the header


def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise InputError(path, "no such file") from None
    except OSError as exc:
        raise InputError(path, f"cannot read file: {exc}") from None


def _open(path: Path):
    try:
        return open(path, "rb")
    except FileNotFoundError:
        raise InputError(path, "no such file") from None
    except OSError as exc:
        raise InputError(path, f"cannot read file: {exc}") from None


def _decode(path: Path, data: bytes, lineno: int) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(path, f"not UTF-8 text: {exc.reason}", where=f"row {lineno}") from None


def _read_head(path: Path) -> _Head:
    """Leading '#' lines -> metadata; the first other non-blank line -> header.

    Read line by line from disk: the data after the header is not loaded here.
    """
    with _open(path) as handle:
        if handle.read(3) != codecs.BOM_UTF8:
            handle.seek(0)
        lineno, comments = 0, []
        for raw_line in iter(handle.readline, b""):
            lineno += 1
            line = _decode(path, raw_line.rstrip(b"\n"), lineno).strip()
            if not line:
                continue
            if line.startswith("#"):
                comments.append((lineno, line))
                continue
            return _Head(comments, lineno, line, handle.tell())
    raise InputError(path, "empty file: no header line and no data")


# The newline before a blank line or a comment line (a lookahead, so that consecutive
# such lines are all found).  Blocks are searched with the newline that ends the line
# before, so every line start is seen.
_SKIPPED_LINE = re.compile(rb"\n(?=[ \t\r]*(?:#|\n))")
_LINE_START = re.compile(rb"\n[ \t\r]*\Z")
_TRAILING_SPACE = b"\r\n \t"
# Bytes per block when a file is scanned without loading it.
_SCAN_BYTES = 1 << 22
# Blank and comment lines among the data that the C reader skips by their line numbers;
# a file with more goes to the line-by-line reader.
_MAX_SKIPPED_LINES = 10_000


def _data_end(handle, start: int) -> int:
    """Offset after the last byte of the file that is not trailing white space."""
    end = handle.seek(0, 2)
    while end > start:
        block_start = max(start, end - _SCAN_BYTES)
        handle.seek(block_start)
        kept = len(handle.read(end - block_start).rstrip(_TRAILING_SPACE))
        if kept:
            return block_start + kept
        end = block_start
    return end


@dataclass
class _Layout:
    """Where the data rows are: after the header, ``n_lines`` lines up to the trailing
    white space, of which the lines ``skipped`` (0-based after the header; blank or
    comment lines) are not data."""

    n_lines: int
    skipped: list
    rows: np.ndarray  # 1-based line number of each data row

    @property
    def n_rows(self) -> int:
        return self.n_lines - len(self.skipped)


def _scan_lines(handle, start: int, end: int, sep: bytes):
    """Newlines and delimiters in ``[start - 1, end)`` and the offsets of the blank and
    comment lines with their line index; None beyond ``_MAX_SKIPPED_LINES`` of them."""
    handle.seek(start - 1)  # the newline that ends the header line
    newlines = delimiters = 0
    skipped = []  # (line index after the header, file offset of the line)
    carry, offset, remaining = b"", start - 1, end - start + 1
    while remaining > 0:
        block = handle.read(min(_SCAN_BYTES, remaining))
        remaining -= len(block)
        text = carry + block
        counted, seen = newlines - (1 if carry else 0), 0  # newlines before text[seen]
        for match in _SKIPPED_LINE.finditer(text):
            counted += text.count(b"\n", seen, match.start() + 1)
            seen = match.start() + 1
            skipped.append((counted - 1, offset - len(carry) + seen))
            if len(skipped) > _MAX_SKIPPED_LINES:
                return None
        newlines += block.count(b"\n")
        delimiters += block.count(sep)
        offset += len(block)
        # a line start cut by the block edge (newline + blanks) is searched again
        tail = _LINE_START.search(text, max(0, text.rfind(b"\n")))
        carry = tail.group() if tail else b""
    return newlines, delimiters, skipped


def _data_layout(path: Path, head: _Head, n_fields: int, delimiter: str) -> _Layout | None:
    """The data rows when every line after the header is a data row with exactly
    ``n_fields`` fields, a blank line or a comment line; None otherwise (or when the
    delimiter is longer than one byte, or there are very many blank and comment lines).

    The file is scanned in blocks of ``_SCAN_BYTES``, never held whole in memory.
    """
    sep = delimiter.encode()
    if len(sep) != 1:
        return None  # a multi-byte delimiter could straddle two blocks
    with _open(path) as handle:
        start = head.body_offset
        end = _data_end(handle, start)
        if end <= start:
            return None
        scanned = _scan_lines(handle, start, end, sep)
        if scanned is None:
            return None
        n_lines, delimiters, skipped = scanned  # the header's newline: one per line start
        for _, line_start in skipped:  # delimiters inside blank and comment lines
            handle.seek(line_start)
            delimiters -= handle.readline(max(end - line_start, 0)).count(sep)
    layout = _Layout(n_lines, [k for k, _ in skipped], np.empty(0, dtype=np.int64))
    if layout.n_rows < 1 or delimiters != layout.n_rows * (n_fields - 1):
        return None
    first = head.header_row + 1
    layout.rows = np.arange(first, first + n_lines, dtype=np.int64)
    if layout.skipped:
        layout.rows = np.delete(layout.rows, layout.skipped)
    return layout


# Rows per chunk of the readers and of the resampling: each chunk is copied into arrays
# allocated once, so memory holds the parsed columns plus one chunk, never a second copy
# of a column.  Tests pass smaller chunks to check that the result does not depend on it.
CHUNK_ROWS = 250_000


class _Labels:
    """Codes of a text column in order of first appearance (as :func:`pandas.factorize`),
    built chunk by chunk into one array, so a long column is never held as Python
    strings."""

    def __init__(self, n_rows: int):
        self.index: dict = {}
        self.codes = np.empty(n_rows, dtype=np.int64)
        self.filled = 0

    def add(self, values) -> None:
        """Add the raw cells of the next rows (missing cells and the cells' blanks and
        double quotes are taken off the distinct values only, not every cell)."""
        codes, uniques = pd.factorize(values, use_na_sentinel=False)
        labels = (u.strip().strip('"') if isinstance(u, str) else "" for u in uniques)
        to_global = np.array(
            [self.index.setdefault(u, len(self.index)) for u in labels], dtype=np.int64
        )
        stop = self.filled + codes.size
        self.codes[self.filled : stop] = to_global[codes] if codes.size else 0
        self.filled = stop

    def result(self):
        """``(codes, labels)``: one code per row and the label of each code."""
        return self.codes[: self.filled], np.array(list(self.index), dtype=object)


def _fast_cells(path, head, layout: _Layout, names, *, delimiter, numeric, text, chunk_rows):
    """Cells of a regular data block parsed in C, or None when any cell is not clean.

    Numeric columns are float64 arrays; text columns are ``(codes, labels)``.
    """
    n_rows = layout.n_rows
    usecols = sorted(names.index(n) for n in (*numeric, *text))
    dtype = {names.index(n): np.float64 for n in numeric} | {names.index(n): str for n in text}
    out = {name: np.empty(n_rows) for name in numeric}
    labels = {name: _Labels(n_rows) for name in text}
    filled = 0
    try:
        with _open(path) as handle:
            handle.seek(head.body_offset)
            chunks = pd.read_csv(
                handle,
                header=None,
                names=list(range(len(names))),
                usecols=usecols,
                dtype=dtype,
                sep=delimiter,
                engine="c",
                nrows=n_rows,
                skiprows=layout.skipped or None,
                skip_blank_lines=False,
                keep_default_na=False,
                na_values=[""],
                encoding="utf-8",
                chunksize=chunk_rows,
            )
            for chunk in chunks:
                stop = filled + len(chunk)
                if stop > n_rows:
                    return None
                for name in numeric:
                    out[name][filled:stop] = chunk[names.index(name)].to_numpy(dtype=float)
                for name in text:
                    labels[name].add(chunk[names.index(name)])
                filled = stop
    except (ValueError, pd.errors.ParserError, UnicodeDecodeError):
        return None
    if filled != n_rows or not all(_all_finite(out[name], chunk_rows) for name in numeric):
        return None
    return out | {name: labels[name].result() for name in text}


def _all_finite(values, chunk_rows: int) -> bool:
    return all(
        np.all(np.isfinite(values[k : k + chunk_rows])) for k in range(0, values.size, chunk_rows)
    )


def _data_lines(path: Path, raw: bytes, head: _Head):
    """Line numbers and texts of the data rows (blank and '#' lines skipped, counted)."""
    text = _decode(path, raw[head.body_offset :], head.header_row + 1)
    numbers, texts = [], []
    for i, line in enumerate(text.splitlines(), start=head.header_row + 1):
        if line.strip() and not line.lstrip().startswith("#"):
            numbers.append(i)
            texts.append(line)
    if not texts:
        raise InputError(path, "no data rows after the header", where=f"row {head.header_row}")
    return np.array(numbers, dtype=np.int64), texts


def _slow_cells(path, numbers, texts, names, *, delimiter, numeric, text):
    """Cells of an irregular block; the first bad row or cell raises with its line."""
    n_fields = len(names)
    for k, line in enumerate(texts):
        count = line.count(delimiter) + 1
        if count != n_fields:
            raise InputError(
                path, f"{count} fields where the header has {n_fields}", where=f"row {numbers[k]}"
            )
    table = pd.read_csv(
        io.StringIO("\n".join(texts)),
        header=None,
        names=list(range(n_fields)),
        sep=delimiter,
        dtype=str,
        na_filter=False,
        engine="c",
        quoting=3,
    )
    out, first_bad = {}, None
    for name in numeric:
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
            f"non-numeric or missing value {excerpt(cell)} in column {name!r}",
            where=f"row {numbers[k]}",
        )
    for name in text:
        labels = _Labels(len(table))
        labels.add(table[names.index(name)])
        out[name] = labels.result()
    return out


@dataclass
class _Table:
    """One CSV file split into metadata, header and the wanted columns' cells."""

    comments: list
    header_row: int
    names: list
    units: list
    rows: np.ndarray  # 1-based line number of each data row
    cells: dict = field(default_factory=dict)


def _read_table(path: Path, delimiter: str, choose, chunk_rows: int | None = None) -> _Table:
    """Read ``path``; ``choose(names, units, comments)`` returns the numeric and the text
    columns to parse (and may raise on a bad header) before any cell is read.

    A regular file (no blank or comment lines among the data, every row complete) is parsed
    straight from disk in C, ``chunk_rows`` rows at a time into float64 columns allocated
    once, so memory holds the parsed columns and one chunk, never the file; anything else
    goes through a line-by-line reader that names the bad row.
    """
    chunk_rows = chunk_rows or CHUNK_ROWS
    head = _read_head(path)
    names, units = _parse_header(path, head.header, delimiter, head.header_row)
    numeric, text = choose(names, units, head.comments)
    layout = _data_layout(path, head, len(names), delimiter)
    cells = None
    if layout is not None:
        cells = _fast_cells(
            path,
            head,
            layout,
            names,
            delimiter=delimiter,
            numeric=numeric,
            text=text,
            chunk_rows=chunk_rows,
        )
        rows = layout.rows
    if cells is None:
        rows, texts = _data_lines(path, _read_bytes(path), head)
        cells = _slow_cells(
            path, rows, texts, names, delimiter=delimiter, numeric=numeric, text=text
        )
    return _Table(head.comments, head.header_row, names, units, rows, cells)


def _parse_header(path: Path, header: str, delimiter: str, header_row: int):
    names, units = [], []
    for k, cell in enumerate(header.split(delimiter)):
        cell = cell.strip().strip('"').strip("'")
        match = _HEADER_CELL.match(cell)
        if match is None or not match["name"]:
            raise InputError(
                path,
                f"cannot read header cell {excerpt(cell)} (expected 'name [unit]')",
                where=f"row {header_row}, column {k + 1}",
            )
        names.append(match["name"].strip().lower())
        units.append(match["unit"].strip() if match["unit"] is not None else None)
    seen = set()
    for name in names:
        if name in seen:
            raise InputError(path, "duplicate column", where=f"column {excerpt(name)}")
        seen.add(name)
    return names, units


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


def _convert(path, kind: str, unit: str | None, values, where: str, rows=None):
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


def _sort_by_time(path, time, rows, what="time", unit="s"):
    """Order of the samples by time (stable); repeated times raise with the second row.

    Descending or unsorted records (some instruments log in reverse) are accepted; the
    caller notes that they were sorted.
    """
    if _strictly_ascending(time):
        return None
    order = np.argsort(time, kind="stable")
    sorted_time = time[order]
    repeated = np.flatnonzero(np.diff(sorted_time) <= 0)
    if repeated.size:
        k = repeated[0] + 1
        first, second = sorted((int(rows[order[k - 1]]), int(rows[order[k]])))
        raise InputError(
            path,
            f"{what} {sorted_time[k]:.6g} {unit} appears twice (rows {first} and {second})",
            where=f"row {second}",
        )
    return order


def _strictly_ascending(values, chunk_rows: int | None = None) -> bool:
    """``np.all(np.diff(values) > 0)`` without a temporary as long as ``values``."""
    chunk_rows = chunk_rows or CHUNK_ROWS
    return all(
        np.all(np.diff(values[k : k + chunk_rows + 1]) > 0)
        for k in range(0, max(values.size - 1, 0), chunk_rows)
    )


def _check_not_negative(path, time, rows):
    bad = np.flatnonzero(time < 0)
    if bad.size:
        k = bad[0]
        raise InputError(
            path,
            f"negative time {time[k]:.6g} s: time counts from the start of the record",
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
                    path,
                    f"metadata {key!r}: {excerpt(value)} is not a number",
                    where=f"row {lineno}",
                ) from None
            meta[name] = float(_convert(path, kind, unit, number, f"row {lineno}"))
        else:
            meta[key] = value if unit is None else f"{value} [{unit}]"
    return meta


# Leading characters that make a spreadsheet read a cell as a formula.
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def _segment_label(value):
    """Integer labels stay integers (segment 1, 2, ...); anything else is a string, with a
    leading quote when it would start a spreadsheet formula (``=``, ``+``, ``-``, ``@``)."""
    try:
        as_float = float(value)
    except (TypeError, ValueError):
        as_float = None
    if as_float is not None and math.isfinite(as_float) and as_float == int(as_float):
        return int(as_float)
    label = str(value)
    return "'" + label if label.startswith(_FORMULA_START) else label


# --------------------------------------------------------------------------- readers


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


def _map_columns(path, names, header_units, roles, options):
    """Header name of each role and the canonical unit of each role that has one.

    ``options.columns`` maps roles to header names (case-insensitive, default: the role);
    ``options.units`` gives a role's unit when the header has none; a unit in both places
    must agree.  Returns ``(wanted, unit_for, ignored)`` with ``ignored`` the other columns.
    """
    columns, units = dict(options.columns or {}), dict(options.units or {})
    for role in list(columns) + list(units):
        if role not in roles:
            raise InputError(path, f"unknown column role {role!r}, expected {list(roles)}")
    wanted = {role: str(columns.get(role, role)).strip().lower() for role in roles}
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
        metadata = _parse_metadata(path, comments)
        fmt = metadata.get("format")
        if fmt is not None and fmt != SEGMENT_FORMAT:
            raise InputError(
                path, f"format {excerpt(fmt)} is not {SEGMENT_FORMAT!r}", where="metadata"
            )
        # Units are checked before the cells, so a wrong header is reported as such.
        wanted, unit_for, ignored = _map_columns(
            path, names, header_units, _SEGMENT_ROLES, ColumnOptions(columns, units)
        )
        mapping.update(metadata=metadata, wanted=wanted, units=unit_for, ignored=ignored)
        return list(wanted.values()), []

    table = _read_table(path, ",", choose, chunk_rows)
    wanted, rows = mapping["wanted"], table.rows
    values = {
        role: _convert(path, role, mapping["units"][role], table.cells[wanted[role]], "", rows=rows)
        for role in SEGMENT_COLUMNS
    }
    del table  # its cells are the columns of `values` (converted in place)
    _check_not_negative(path, values["time"], rows)
    order = _sort_by_time(path, values["time"], rows)
    if order is not None:
        values = {role: v[order] for role, v in values.items()}
        rows = rows[order]
    return _raw_segment(path, values, rows, mapping, time_sorted=order is not None)


def _raw_segment(path, values, rows, mapping, time_sorted) -> RawSegment:
    metadata = mapping["metadata"]
    time = values["time"]
    t0, t_rise, rise_source, detected, method = _detect_rise(
        path, time, values["strain"], rows, metadata.get("rise_time_s")
    )
    if not t_rise >= 0:
        raise InputError(path, f"rise time {t_rise!r} s is negative", where="metadata")
    if time.base is None and time.flags.writeable:
        time -= t0  # the reader's own array: shifted in place, not copied
    else:
        time = time - t0
    return RawSegment(
        source=str(path),
        segment=_segment_label(metadata.get("segment", path.stem)),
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
    monotonic and the storage modulus positive (rows named otherwise).  Other columns are
    ignored.
    """
    path = Path(path)
    units = {}

    def choose(names, header_units, comments):
        fmt = _parse_metadata(path, comments).get("format")
        if fmt is not None and fmt != SWEEP_FORMAT:
            raise InputError(
                path, f"format {excerpt(fmt)} is not {SWEEP_FORMAT!r}", where="metadata"
            )
        for name in SWEEP_COLUMNS:
            if name not in names:
                raise InputError(path, "missing column", where=f"column {name!r}")
        for name, kind in SWEEP_COLUMNS.items():
            if kind is not None:
                where = f"column {name!r}"
                units[name] = canonical_unit(path, kind, header_units[names.index(name)], where)
        return list(SWEEP_COLUMNS), []

    table = _read_table(path, ",", choose)
    values = {
        name: table.cells[name]
        if kind is None
        else _convert(path, kind, units[name], table.cells[name], "", rows=table.rows)
        for name, kind in SWEEP_COLUMNS.items()
    }
    _check_increasing(path, values["temperature"], table.rows, what="temperature", unit="degC")
    bad = np.flatnonzero(values["storage_modulus"] <= 0)
    if bad.size:
        raise InputError(
            path, "storage modulus must be positive", where=f"row {table.rows[bad[0]]}"
        )
    return pd.DataFrame(
        {
            "temperature_C": values["temperature"],
            "storage_MPa": values["storage_modulus"],
            "loss_MPa": values["loss_modulus"],
            "tan_delta": values["tan_delta"],
        }
    )


def _check_increasing(path, values, rows, what, unit):
    bad = np.flatnonzero(np.diff(values) <= 0)
    if bad.size:
        k = bad[0] + 1
        raise InputError(
            path,
            f"{what} not strictly increasing ({values[k - 1]:.6g} {unit}, then "
            f"{values[k]:.6g} {unit})",
            where=f"row {rows[k]}",
        )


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
        wanted, unit_for, ignored = _map_columns(
            path, names, header_units, _LONG_ROLE_UNITS, ColumnOptions(columns, units)
        )
        mapping.update(wanted=wanted, units=unit_for, ignored=ignored)
        return [wanted[r] for r in ("time", "modulus", "temperature")], [wanted["segment"]]

    table = _read_table(path, delimiter, choose, chunk_rows)
    wanted, rows = mapping["wanted"], table.rows
    values = {
        role: _convert(path, role, mapping["units"][role], table.cells[wanted[role]], "", rows)
        for role in ("time", "modulus", "temperature")
    }
    _check_not_negative(path, values["time"], rows)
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
    order = _sort_by_time(path, time, rows, what=f"time of segment {excerpt(label)}")
    take = slice(None) if order is None else order
    return RawSegment(
        source=str(path),
        segment=_segment_label(label),
        time_s=time[take],
        temperature_C=values["temperature"][part][take],
        rows=rows[take],
        modulus_MPa=values["modulus"][part][take],
        metadata={"segment_id": str(label)},
        ignored_columns=tuple(mapping["ignored"]),
        time_sorted=order is not None,
    )


# --------------------------------------------------------------------------- processing


def _bin_index(x, points_per_decade: int):
    # The 1e-9 guards samples that sit exactly on an edge against log10 round-off.
    return np.floor(x * points_per_decade + 1e-9).astype(np.int64)


def _bin_sums(x, y, inverse, counts):
    """Bin means of x and y, and for the bins of >= 3 samples (``usable``) the squared
    residuals of y about the bin's straight line and their degrees of freedom."""
    x_mean = np.bincount(inverse, weights=x) / counts
    y_mean = np.bincount(inverse, weights=y) / counts
    dx = x - x_mean[inverse]
    dy = y - y_mean[inverse]
    sxy = np.bincount(inverse, weights=dx * dy)
    sxx = np.bincount(inverse, weights=np.square(dx, out=dx))
    syy = np.bincount(inverse, weights=np.square(dy, out=dy))
    usable = (counts >= 3) & (sxx > 0)
    ssr = syy[usable] - sxy[usable] ** 2 / sxx[usable]
    return x_mean, y_mean, ssr, int(np.sum(counts[usable] - 2)), usable


def _pooled_noise(ssr, dof: int) -> float:
    return math.sqrt(max(float(np.sum(ssr)), 0.0) / dof) if dof > 0 else float("nan")


def _bins_noise_model(y_mean, counts, ssr, usable) -> NoiseModel | None:
    """The relative + absolute noise model from the usable bins' residuals."""
    return fit_noise_model(10.0 ** y_mean[usable], ssr, counts[usable] - 2)


class LogBins:
    """:func:`log_resample` as a streaming reduction over samples in ascending time.

    :meth:`add` takes the samples chunk by chunk.  A bin is reduced once a later sample
    lies beyond it, from all its samples in their order, so every sum is accumulated
    exactly as over the whole record and the result does not depend on where the chunks
    end; the samples of the bin still open at the end of a chunk are carried to the next
    (at most one bin: about 11 % of a uniformly sampled record at 20 points per decade).
    """

    def __init__(self, points_per_decade: int):
        self.points_per_decade = points_per_decade
        self._open = (np.empty(0), np.empty(0))  # log10 t, log10 E of the open bin
        self._open_bin = None
        self._closed = []  # (x_mean, y_mean, counts, ssr, usable) of reduced runs of bins
        self._dof = 0

    def add(self, time_s, modulus_MPa) -> None:
        """Add samples (time ascending, and later than every sample added before)."""
        x = np.log10(np.asarray(time_s, dtype=float))
        y = np.log10(np.asarray(modulus_MPa, dtype=float))
        self._add_binned(x, y, _bin_index(x, self.points_per_decade))

    def _add_binned(self, x, y, bins) -> None:
        if not bins.size:
            return
        if np.any(bins[1:] < bins[:-1]) or (
            self._open_bin is not None and bins[0] < self._open_bin
        ):
            raise ValueError("LogBins.add: samples must come in ascending time")
        if self._open_bin is not None:
            x = np.concatenate((self._open[0], x))
            y = np.concatenate((self._open[1], y))
            bins = np.concatenate((np.full(self._open[0].size, self._open_bin), bins))
        last = int(np.searchsorted(bins, bins[-1]))
        self._reduce(x[:last], y[:last], bins[:last])
        self._open, self._open_bin = (x[last:].copy(), y[last:].copy()), int(bins[-1])

    def _reduce(self, x, y, bins) -> None:
        if not bins.size:
            return
        starts = np.concatenate(([0], np.flatnonzero(bins[1:] != bins[:-1]) + 1))
        counts = np.diff(np.append(starts, bins.size))
        inverse = np.repeat(np.arange(counts.size), counts)
        x_mean, y_mean, ssr, dof, usable = _bin_sums(x, y, inverse, counts)
        self._closed.append((x_mean, y_mean, counts, ssr, usable))
        self._dof += dof

    def _close(self):
        """Reduce the open bin; the concatenated bin arrays (None without samples)."""
        if self._open_bin is not None:
            x, y = self._open
            self._reduce(x, y, np.full(x.size, self._open_bin))
            self._open, self._open_bin = (np.empty(0), np.empty(0)), None
        if not self._closed:
            return None
        return tuple(np.concatenate(c) for c in zip(*self._closed, strict=True))

    def result(self):
        """``(time_s, modulus_MPa, counts, noise)`` as :func:`log_resample` returns them."""
        closed = self._close()
        if closed is None:
            empty = np.empty(0)
            return empty, empty, np.empty(0, dtype=np.int64), float("nan")
        x_mean, y_mean, counts, ssr, _ = closed
        return 10.0**x_mean, 10.0**y_mean, counts, _pooled_noise(ssr, self._dof)

    def noise_model(self) -> NoiseModel | None:
        """The relative + absolute noise model of the samples added
        (:mod:`smpvisco.identification.noise_model`; None without a usable bin)."""
        closed = self._close()
        if closed is None:
            return None
        _, y_mean, counts, ssr, usable = closed
        return _bins_noise_model(y_mean, counts, ssr, usable)


def log_resample(time_s, modulus_MPa, points_per_decade: int):
    """Geometric-mean resampling on log-uniform bins (edges 10^(k / points_per_decade)).

    Returns (time_s, modulus_MPa, counts, noise), with ``noise`` the pooled per-sample
    standard deviation of log10 E about a straight line within each bin of >= 3 samples
    (NaN if there is no such bin).  Samples in ascending time go through :class:`LogBins`;
    others are binned with a sort of the bin indices.
    """
    return _log_resample_with_model(time_s, modulus_MPa, points_per_decade)[:4]


def _log_resample_with_model(time_s, modulus_MPa, points_per_decade: int):
    """:func:`log_resample` and, fifth, the samples' :class:`NoiseModel` (or None)."""
    x = np.log10(np.asarray(time_s, dtype=float))
    y = np.log10(np.asarray(modulus_MPa, dtype=float))
    bins = _bin_index(x, points_per_decade)
    if bins.size and np.all(bins[1:] >= bins[:-1]):
        resampler = LogBins(points_per_decade)
        resampler._add_binned(x, y, bins)
        return (*resampler.result(), resampler.noise_model())
    _, inverse, counts = np.unique(bins, return_inverse=True, return_counts=True)
    x_mean, y_mean, ssr, dof, usable = _bin_sums(x, y, inverse, counts)
    model = _bins_noise_model(y_mean, counts, ssr, usable)
    return 10.0**x_mean, 10.0**y_mean, counts, _pooled_noise(ssr, dof), model


class _WholeRecord:
    """The kept samples of a record whose time is not ascending, binned at the end."""

    def __init__(self, points_per_decade: int):
        self.points_per_decade = points_per_decade
        self._parts = []

    def add(self, time_s, modulus_MPa) -> None:
        self._parts.append((time_s, modulus_MPa))

    def _binned(self):
        time_s, modulus_MPa = (np.concatenate(c) for c in zip(*self._parts, strict=True))
        return _log_resample_with_model(time_s, modulus_MPa, self.points_per_decade)

    def result(self):
        return self._binned()[:4]

    def noise_model(self) -> NoiseModel | None:
        return self._binned()[4]


def _check_single_temperature(seg: RawSegment, opts: IngestOptions, chunk_rows: int) -> float:
    """The segment's median temperature; raises when a reading or the set point is off."""
    T = seg.temperature_C
    median_T = float(np.median(T))
    k, largest = 0, -1.0
    for start in range(0, T.size, chunk_rows):
        deviation = np.abs(T[start : start + chunk_rows] - median_T)
        j = int(np.argmax(deviation))
        if deviation[j] > largest:  # the first of equal deviations, as argmax over all
            k, largest = start + j, float(deviation[j])
    if largest > opts.temperature_tolerance_C:
        raise InputError(
            seg.source,
            f"temperature {T[k]:.3f} degC is {largest:.3f} degC from the segment median "
            f"{median_T:.3f} degC (tolerance {opts.temperature_tolerance_C} degC): more than "
            "one temperature in this segment",
            where=f"row {seg.rows[k]}",
        )
    setpoint = seg.metadata.get("temperature_setpoint_C")
    mean_T = float(np.mean(T))
    if setpoint is not None and abs(mean_T - setpoint) > opts.setpoint_tolerance_C:
        raise InputError(
            seg.source,
            f"set point {setpoint:.3f} degC but the temperature column averages {mean_T:.3f} "
            f"degC ({abs(mean_T - setpoint):.3f} degC apart, tolerance "
            f"{opts.setpoint_tolerance_C} degC): wrong set point or wrong file",
            where="metadata 'temperature_setpoint'",
        )
    return median_T


def _hold_strain(seg: RawSegment) -> float | None:
    """Median strain after the rise (None for a long table, which gives the modulus)."""
    if seg.modulus_MPa is not None:
        return None
    in_hold = seg.time_s >= (seg.rise_time_s or 0.0)
    if not np.any(in_hold):
        raise InputError(seg.source, "no samples after the strain rise", where="column 'time'")
    # the masked copy is ours, so the median may partition it in place (same value)
    hold_strain = float(np.median(seg.strain[in_hold], overwrite_input=True))
    if hold_strain == 0.0:
        raise InputError(seg.source, "the hold strain is zero", where="column 'strain'")
    return hold_strain


@dataclass
class _ModulusCheck:
    """First non-positive modulus in the hold and first non-finite one, over the chunks."""

    non_positive: tuple | None = None  # (index, value)
    non_finite: tuple | None = None

    def scan(self, start: int, modulus, hold) -> bool:
        """Record this chunk's first bad values; True when the chunk is clean."""
        if self.non_positive is None:
            bad = np.flatnonzero(hold & ~(modulus > 0))
            if bad.size:
                self.non_positive = (start + bad[0], modulus[bad[0]])
        if self.non_finite is None:
            bad = np.flatnonzero(~np.isfinite(modulus))
            if bad.size:
                self.non_finite = (start + bad[0], modulus[bad[0]])
        return self.non_positive is None and self.non_finite is None

    def raise_first(self, seg: RawSegment) -> None:
        if self.non_positive is not None:
            k, value = self.non_positive
            raise InputError(
                seg.source,
                f"non-positive modulus {value:.4g} MPa in the hold",
                where=f"row {seg.rows[k]}",
            )
        if self.non_finite is not None:
            k, value = self.non_finite
            raise InputError(
                seg.source,
                f"modulus {value:.4g} MPa is not finite (stress over hold strain overflows)",
                where=f"row {seg.rows[k]}",
            )


def _resample_kept(seg: RawSegment, hold_strain, t_keep: float, opts, chunk_rows: int):
    """Modulus, trim, half-rise shift and log binning, ``chunk_rows`` samples at a time
    (no temporary as long as the record); returns (resampled, n_kept)."""
    t, t_rise = seg.time_s, seg.rise_time_s or 0.0
    ascending = _strictly_ascending(t, chunk_rows)
    resampler = (LogBins if ascending else _WholeRecord)(opts.points_per_decade)
    check, n_kept = _ModulusCheck(), 0
    for start in range(0, t.size, chunk_rows):
        part = slice(start, start + chunk_rows)
        t_part = t[part]
        if hold_strain is None:
            modulus = seg.modulus_MPa[part]
        else:
            with np.errstate(over="ignore"):
                modulus = seg.stress_MPa[part] / hold_strain
        t_corrected = t_part - 0.5 * t_rise
        keep = (t_part >= t_keep) & (t_corrected > 0)
        hold = t_part >= t_rise if hold_strain is not None else keep
        n_kept += int(np.count_nonzero(keep))
        if check.scan(start, modulus, hold):
            resampler.add(t_corrected[keep], modulus[keep])
    check.raise_first(seg)
    if not n_kept:
        empty = np.empty(0)
        return {
            "time": empty,
            "modulus": empty,
            "counts": empty,
            "noise": float("nan"),
            "noise_model": None,
        }, 0
    time_r, modulus_r, counts, noise = resampler.result()
    resampled = {"time": time_r, "modulus": modulus_r, "counts": counts, "noise": noise}
    return {**resampled, "noise_model": resampler.noise_model()}, n_kept


def _prepare_one(seg: RawSegment, opts: IngestOptions, chunk_rows: int):
    """Trim, correct, resample one segment; returns (time, modulus, report entry)."""
    _check_single_temperature(seg, opts, chunk_rows)
    hold_strain = _hold_strain(seg)
    t_keep = max(opts.trim_rise_times * (seg.rise_time_s or 0.0), opts.min_time_s)
    resampled, n_kept = _resample_kept(seg, hold_strain, t_keep, opts, chunk_rows)
    time_r = resampled["time"]
    if time_r.size < opts.min_points:
        raise InputError(
            seg.source,
            f"only {time_r.size} resampled points ({n_kept} samples) remain after trimming "
            f"t < {t_keep:.4g} s; at least {opts.min_points} are needed",
        )
    entry = _report_entry(seg, hold_strain, t_keep, n_kept, resampled)
    entry["_counts"] = resampled["counts"]
    return time_r, resampled["modulus"], entry


def _report_entry(seg: RawSegment, hold_strain, t_keep, n_kept, resampled) -> dict:
    T, noise, counts = seg.temperature_C, resampled["noise"], resampled["counts"]
    time_r, modulus_r = resampled["time"], resampled["modulus"]
    return {
        "segment": seg.segment,
        "file": seg.source,
        "n_raw": int(seg.time_s.size),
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
        "time_sorted": seg.time_sorted,
        "ignored_columns": list(seg.ignored_columns),
        "label_quoted": isinstance(seg.segment, str) and seg.segment.startswith("'"),
        "hold_strain": hold_strain,
        "strain_step_metadata": seg.metadata.get("strain_step"),
        "trim_time_s": t_keep,
        "noise_log10E_sample": None if math.isnan(noise) else noise,
        "noise_log10E_resampled": (
            None if math.isnan(noise) else noise * math.sqrt(float(np.mean(1.0 / counts)))
        ),
        "noise_log10E_model": _model_entry(resampled["noise_model"], hold_strain),
        "time_min_s": float(time_r[0]),
        "time_max_s": float(time_r[-1]),
        "modulus_min_MPa": float(np.min(modulus_r)),
        "modulus_max_MPa": float(np.max(modulus_r)),
    }


def _model_entry(model: NoiseModel | None, hold_strain) -> dict | None:
    """The report's ``noise_log10E_model``: the model and, for a segment CSV, its
    absolute part as stress (the force resolution over the cross-section)."""
    if model is None:
        return None
    entry = model.to_dict()
    if hold_strain is not None:
        entry["absolute_sd_stress_MPa"] = model.absolute_sd_MPa * abs(hold_strain)
    return entry


def _raise_collected(errors: list[InputError], source) -> None:
    if len(errors) == 1:
        raise errors[0]
    if errors:
        # The first problem leads the message, so the first line already names a file and
        # a place; the others follow, one per line.
        listing = "\n  ".join(str(e) for e in errors[1:])
        first = errors[0]
        raise InputError(
            first.source,
            f"{first.problem} [1 of {len(errors)} problems; the others:\n  {listing}]",
            where=first.where,
        )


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


_REPORTED_OPTIONS = (
    "trim_rise_times",
    "min_time_s",
    "points_per_decade",
    "min_points",
    "temperature_tolerance_C",
    "setpoint_tolerance_C",
)


def prepare_segments(
    raw_segments,
    trim_rise_times: float = 10.0,
    min_time_s: float = 0.0,
    points_per_decade: int = 20,
    min_points: int = 10,
    temperature_tolerance: float = 1.0,
    *,
    setpoint_tolerance: float = 5.0,
    chunk_rows: int | None = None,
):
    """Validate, trim, correct for the finite rise and log-resample the segments.

    Returns ``(frame, report)``: the long table ``segment, temperature_C, time_s,
    modulus_MPa, n_samples`` (segments by ascending temperature, time ascending within
    each; ``n_samples`` raw samples behind each point) and a
    JSON-ready report with one entry per segment (same order).  All segments are checked
    before anything is returned; several problems are raised together.  Each record is
    processed ``chunk_rows`` samples at a time (default ``CHUNK_ROWS``; the result does
    not depend on it).
    """
    chunk_rows = chunk_rows or CHUNK_ROWS
    opts = _processing_options(
        IngestOptions(
            trim_rise_times=trim_rise_times,
            min_time_s=min_time_s,
            points_per_decade=points_per_decade,
            min_points=min_points,
            temperature_tolerance_C=temperature_tolerance,
            setpoint_tolerance_C=setpoint_tolerance,
        )
    )
    _check_options(opts)
    raw_segments = list(raw_segments)
    if not raw_segments:
        raise InputError("segments", "no segments to prepare")
    _check_trim(opts, any((seg.rise_time_s or 0.0) > 0 for seg in raw_segments))
    errors, prepared = [], []
    for seg in raw_segments:
        try:
            prepared.append(_prepare_one(seg, opts, chunk_rows))
        except InputError as exc:
            errors.append(exc)
    _raise_collected(errors, "segments")
    return _across_and_assemble(prepared, opts)


def _processing_options(opts: IngestOptions) -> IngestOptions:
    """``opts`` with the numbers :func:`prepare_segments` works with in their types."""
    return replace(
        opts,
        trim_rise_times=float(opts.trim_rise_times),
        min_time_s=float(opts.min_time_s),
        points_per_decade=int(opts.points_per_decade),
        min_points=int(opts.min_points),
        temperature_tolerance_C=float(opts.temperature_tolerance_C),
        setpoint_tolerance_C=float(opts.setpoint_tolerance_C),
    )


def _check_trim(opts: IngestOptions, any_rise: bool) -> None:
    if opts.trim_rise_times < 1 and any_rise:
        raise InputError(
            "ingest options",
            f"trim_rise_times = {opts.trim_rise_times} < 1 keeps samples inside the strain rise",
            where="trim_rise_times",
        )


def _across_and_assemble(prepared, opts: IngestOptions):
    entries = [p[2] for p in prepared]
    _raise_collected(_check_across(entries, opts.temperature_tolerance_C), "segments")
    return _assemble(prepared, entries, opts)


def _assemble(prepared, entries, opts: IngestOptions):
    """The long table (segments by ascending temperature) and the report."""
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
                    # per-sample noise at its modulus / sqrt(n_samples) (the bootstrap
                    # draws from it)
                    "n_samples": entry.pop("_counts").astype(np.int64),
                }
            )
        )
    frame = pd.concat(frames, ignore_index=True)
    report = {
        "n_segments": len(entries),
        "options": {k: v for k, v in asdict(opts).items() if k in _REPORTED_OPTIONS},
        "temperature_range_C": [
            float(frame["temperature_C"].min()),
            float(frame["temperature_C"].max()),
        ],
        "warnings": _warnings(entries),
        "segments": [entries[i] for i in order],
    }
    return frame, report


def _warnings(entries) -> list[str]:
    """Inconsistencies and repairs that do not invalidate the data but deserve a look."""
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
        if e["time_sorted"]:
            out.append(f"{e['file']}: segment {e['segment']!r}: time was not ascending; sorted")
        if e["label_quoted"]:
            out.append(
                f"{e['file']}: segment label {e['segment']!r} quoted so that spreadsheets "
                "do not read it as a formula"
            )
    ignored = sorted({(e["file"], c) for e in entries for c in e["ignored_columns"]})
    for file in sorted({f for f, _ in ignored}):
        names = ", ".join(repr(c) for f, c in ignored if f == file)
        out.append(f"{file}: extra columns ignored: {names}")
    return out


def _check_options(opts: IngestOptions) -> None:
    checks = [
        ("trim_rise_times", opts.trim_rise_times >= 0),
        ("min_time_s", opts.min_time_s >= 0),
        ("points_per_decade", opts.points_per_decade >= 1),
        ("min_points", opts.min_points >= 1),
        ("temperature_tolerance_C", opts.temperature_tolerance_C > 0),
        ("setpoint_tolerance_C", opts.setpoint_tolerance_C > 0),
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


def _read_file(path, format: str, opts: IngestOptions, chunk_rows: int) -> list[RawSegment]:
    if format == "segments":
        return [read_segment_csv(path, opts.columns, opts.units, chunk_rows=chunk_rows)]
    columns = {**(opts.columns or {}), **(opts.long_columns or {})}
    units = {**(opts.units or {}), **(opts.long_units or {})}
    return read_long_table(path, columns, units, opts.delimiter, chunk_rows=chunk_rows)


@dataclass
class _DatasetProblems:
    """Problems found while the files are read and prepared one after the other, raised
    in the order a read of the whole dataset first would raise them."""

    unreadable: list = field(default_factory=list)  # at most one per file
    repeated_ids: list = field(default_factory=list)
    segments: list = field(default_factory=list)
    any_rise: bool = False

    def reportable(self, opts: IngestOptions) -> bool:
        """Whether a segment problem found now could still be the one raised."""
        trim_refused = self.any_rise and opts.trim_rise_times < 1
        return not (self.unreadable or self.repeated_ids or trim_refused)

    def raise_first(self, source, opts: IngestOptions) -> None:
        _raise_collected(self.unreadable, source)
        _raise_collected(self.repeated_ids, "dataset")
        _check_trim(opts, self.any_rise)
        _raise_collected(self.segments, "segments")


def _read_and_prepare(files, format: str, opts: IngestOptions, chunk_rows: int):
    """Every file read and its segments prepared before the next file is read, so only
    one file's samples are in memory at a time.  Returns ``(prepared, problems)``."""
    problems, prepared, first_file = _DatasetProblems(), [], {}
    where = "metadata 'segment'" if format == "segments" else "column 'segment'"
    for path in files:
        try:
            segments = _read_file(path, format, opts, chunk_rows)
        except InputError as exc:
            problems.unreadable.append(exc)
            continue
        for seg in segments:
            if seg.segment in first_file:
                problems.repeated_ids.append(
                    InputError(
                        seg.source,
                        f"segment id {seg.segment!r} also used in {first_file[seg.segment]}",
                        where=where,
                    )
                )
            first_file.setdefault(seg.segment, seg.source)
            problems.any_rise |= (seg.rise_time_s or 0.0) > 0
            if problems.reportable(opts):
                try:
                    prepared.append(_prepare_one(seg, opts, chunk_rows))
                except InputError as exc:
                    problems.segments.append(exc)
        del segments
    return prepared, problems


def load_dataset(
    paths_or_dir, format: str = "segments", options=None, *, chunk_rows: int | None = None
):
    """Read and validate ALL files of a dataset, then prepare the segments.

    ``paths_or_dir``: a folder (files matching ``options['pattern']``), one file, or a list
    of files.  ``format``: ``"segments"`` (one segment CSV per file) or ``"long"`` (long
    tables).  ``options``: the ``ingest`` config keys and the dataset's column and unit
    mapping (``columns``/``units``, for long tables also ``long_columns``/``long_units``;
    see :class:`IngestOptions`).  ``chunk_rows``: rows per chunk of the readers and of
    the resampling (default ``CHUNK_ROWS``; the result does not depend on it).
    Returns ``(frame, report)`` as :func:`prepare_segments`; raises InputError (all
    problems found, at most one per file) before returning anything.  A dataset of one
    segment is refused: shifting needs at least two temperatures.  Files are read and
    prepared one at a time, so memory holds one file's samples, not the dataset's.
    """
    chunk_rows = chunk_rows or CHUNK_ROWS
    opts = IngestOptions.from_mapping(options)
    _check_options(opts)
    if format not in ("segments", "long"):
        raise InputError("dataset", f"unknown format {format!r}, expected 'segments' or 'long'")
    files = _resolve_files(paths_or_dir, opts.pattern)
    source = paths_or_dir if isinstance(paths_or_dir, str | Path) else "dataset"
    opts = _processing_options(opts)
    prepared, problems = _read_and_prepare(files, format, opts, chunk_rows)
    problems.raise_first(source, opts)
    frame, report = _across_and_assemble(prepared, opts)
    if len(prepared) < 2:
        only = prepared[0][2]
        raise InputError(
            only["file"],
            f"only one segment ({only['segment']!r}) in the dataset: a master curve needs "
            "segments at two or more temperatures",
        )
    report["format"] = format
    report["files"] = [str(p) for p in files]
    return frame, report


def check_reference_temperature(T_ref: float, report: dict, tolerance_C: float) -> None:
    """Refuse a reference temperature outside the segment temperatures.

    ``report`` is the ingest report; T_ref may lie up to ``tolerance_C`` outside the span
    (the shift then takes the nearest segment as reference, as the shifting does).
    """
    low, high = report["temperature_range_C"]
    if not (low - tolerance_C <= float(T_ref) <= high + tolerance_C):
        raise InputError(
            "config",
            f"T_ref = {T_ref} degC lies outside the segment temperatures "
            f"{low:.2f}..{high:.2f} degC of the dataset",
            where="mastercurve.T_ref",
        )
