"""Text tables read from bytes: the machinery every CSV reader of the package shares.

A table file is ``#`` comment and metadata lines, one header row of ``name [unit]`` cells
and numeric (or label) rows. :func:`read_text_table` reads the head line by line, lets the
caller choose the columns from the header (and refuse a bad one) before any cell is read,
then parses the cells.

Memory.  A regular file is never held as text: the header is read line by line, the
data are scanned in blocks for blank and comment lines, and the cells are parsed in C
``CHUNK_ROWS`` rows at a time into float64 columns allocated once (a file with blank or
comment lines among the data, or with a bad cell, goes to the line-by-line reader, which
holds the text to name the row).  Rows are named by their 1-based line number in the file,
header and comment lines counted, as a text editor shows it.

Also here: the checks on a time column every reader applies (ascending or sorted, no
repeated or negative times) and the segment labels as written to the outputs.
"""

from __future__ import annotations

import codecs
import io
import math
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.header_units import parse_header, units_row_fields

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
    body_offset: int  # byte offset of the first line after the header (and its units row)
    units_row: list | None = None  # the fields of a units row under the names, if any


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
            head = _Head(comments, lineno, line, handle.tell())
            # a units row under the names (header_units): the data start after it
            units = units_row_fields(_decode(path, handle.readline().rstrip(b"\n"), lineno + 1))
            if units is None:
                handle.seek(head.body_offset)
            else:
                head.units_row, head.header_row, head.body_offset = units, lineno + 1, handle.tell()
            return head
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
class TextTable:
    """One CSV file split into metadata, header and the wanted columns' cells."""

    comments: list
    header_row: int
    names: list
    units: list
    rows: np.ndarray  # 1-based line number of each data row
    cells: dict = field(default_factory=dict)


def _read_cr_only(path: Path, delimiter: str, choose, chunk_rows):
    """A file whose lines end in CR alone (no LF in its first block) read from a copy with
    LF ends (same bytes and line numbers), messages naming the original; else None."""
    with _open(path) as handle:
        head = handle.read(1 << 16)
    if b"\n" in head or b"\r" not in head:
        return None
    with tempfile.TemporaryDirectory() as folder:
        copy = Path(folder) / path.name
        copy.write_bytes(_read_bytes(path).replace(b"\r", b"\n"))
        try:
            return read_text_table(copy, delimiter, choose, chunk_rows)
        except InputError as exc:
            raise InputError(path, exc.problem, exc.where) from None


def read_text_table(path: Path, delimiter: str, choose, chunk_rows: int | None = None) -> TextTable:
    """Read ``path``; ``choose(names, units, comments)`` returns the numeric and the text
    columns to parse (and may raise on a bad header) before any cell is read.

    A regular file (no blank or comment lines among the data, every row complete) is parsed
    straight from disk in C, ``chunk_rows`` rows at a time into float64 columns allocated
    once, so memory holds the parsed columns and one chunk, never the file; anything else
    goes through a line-by-line reader that names the bad row.
    """
    cr_only = _read_cr_only(path, delimiter, choose, chunk_rows)
    if cr_only is not None:
        return cr_only
    chunk_rows = chunk_rows or CHUNK_ROWS
    head = _read_head(path)
    names, units = parse_header(path, head.header, delimiter, head.header_row, head.units_row)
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
    return TextTable(head.comments, head.header_row, names, units, rows, cells)


def sort_by_time(path, time, rows, what="time", unit="s"):
    """Order of the samples by time (stable); repeated times raise with the second row.

    Descending or unsorted records (some instruments log in reverse) are accepted; the
    caller notes that they were sorted.
    """
    if strictly_ascending(time):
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


def strictly_ascending(values, chunk_rows: int | None = None) -> bool:
    """``np.all(np.diff(values) > 0)`` without a temporary as long as ``values``."""
    chunk_rows = chunk_rows or CHUNK_ROWS
    return all(
        np.all(np.diff(values[k : k + chunk_rows + 1]) > 0)
        for k in range(0, max(values.size - 1, 0), chunk_rows)
    )


def check_not_negative(path, time, rows):
    bad = np.flatnonzero(time < 0)
    if bad.size:
        k = bad[0]
        raise InputError(
            path,
            f"negative time {time[k]:.6g} s: time counts from the start of the record",
            where=f"row {rows[k]}",
        )


# Leading characters that make a spreadsheet read a cell as a formula.
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def segment_label(value):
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
