"""A text table as instrument software exports it: encoding, line ends, delimiter, units row.

The readers of master curves and frequency sweeps take a table file as it comes out of the
instrument (docs/instrument-exports.md).  This module turns its bytes into names, units and
data cells, detecting on the way, and recording for the ingest report:

* the encoding: a byte order mark (UTF-8, UTF-16), else UTF-8, else UTF-16 without BOM
  (every other byte zero), else cp1252 / latin-1 (the degree sign is byte 0xB0 in both);
  bytes that are none of these (NUL bytes, control characters) are "not a text table";
* line ends: LF, CRLF or CR alone;
* ``#`` lines above the header (``# key [unit]: value`` metadata) and blank or ``#`` lines
  among the data (skipped and counted);
* the delimiter, from the header line: tab, semicolon, comma, else runs of spaces (aligned
  columns); double-quoted fields are unquoted, ``[...]`` stays one field;
* a units row under the names (no field of it reads as a number), or ``header_rows`` given;
* trailer lines after the data (a line with the wrong number of fields whose first field is
  not a number, with no data row after it: the Netzsch ``]11[SAMPLE-ID_...`` line).

Every refusal names the file and the row (file line) and says what is wrong.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from smpvisco.core.errors import InputError

_BOMS = ((b"\xef\xbb\xbf", "utf-8-sig"), (b"\xff\xfe", "utf-16"), (b"\xfe\xff", "utf-16"))
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0e-\x1f\x7f]")
_LINE_END = re.compile(r"\r\n|\r|\n")
_METADATA = re.compile(
    r"^\s*#\s*(?P<key>[^:\[\]]+?)\s*(?:\[(?P<unit>[^\]]*)\])?\s*:\s*(?P<value>.*?)\s*$"
)
# A field of whitespace-aligned text: a bracketed unit (may hold spaces), a quoted field,
# or a run of non-space characters.
_ALIGNED_FIELD = re.compile(r"\[[^\]]*\]|\"[^\"]*\"|\S+")
_MAX_ECHO = 40


@dataclass(frozen=True)
class ExportTable:
    """The fields of a text table as read: names, units, data cells and their file lines."""

    source: str
    names: list  # header names, stripped (units kept in them when no units row)
    units_row: list | None  # the units row's fields (brackets removed), or None
    cells: list  # data rows: lists of stripped, unquoted fields
    rows: np.ndarray  # 1-based file line of each data row
    metadata: dict = field(default_factory=dict)  # key -> (value text, unit or None)
    layout: dict = field(default_factory=dict)  # encoding, delimiter, header_rows, ...


def _echo(text: str) -> str:
    return repr(text if len(text) <= _MAX_ECHO else text[:_MAX_ECHO] + "...")


def decode(path, data: bytes) -> tuple[str, str]:
    """The text of ``data`` and the encoding it was read in (see the module docstring)."""
    if not data.strip():
        raise InputError(path, "empty file")
    for bom, encoding in _BOMS:
        if data.startswith(bom):
            try:
                return data.decode(encoding), encoding.replace("-sig", "") + " with BOM"
            except UnicodeDecodeError as exc:
                raise InputError(path, f"not valid {encoding}: {exc.reason}") from None
    zeros_odd, zeros_even = data[1::2].count(0), data[0::2].count(0)
    half = len(data) // 2
    if half and max(zeros_odd, zeros_even) > 0.9 * half:
        encoding = "utf-16-le" if zeros_odd > zeros_even else "utf-16-be"
        try:
            return data.decode(encoding), encoding
        except UnicodeDecodeError:
            pass
    try:
        text, encoding = data.decode("utf-8"), "utf-8"
    except UnicodeDecodeError:
        try:
            text, encoding = data.decode("cp1252"), "cp1252"
        except UnicodeDecodeError:
            text, encoding = data.decode("latin-1"), "latin-1"
    bad = _CONTROL.search(text)
    if bad:
        line = text.count("\n", 0, bad.start()) + 1
        raise InputError(
            path,
            f"not a text table (byte {ord(bad.group()):#04x}: neither UTF-8, UTF-16, "
            "cp1252 nor latin-1 text)",
            where=f"row {line}",
        )
    return text, encoding


def _delimiter(header: str) -> str:
    for sep in ("\t", ";", ","):
        if sep in header:
            return sep
    return "aligned"


def _split(line: str, delimiter: str) -> list:
    if delimiter == "aligned":
        fields = _ALIGNED_FIELD.findall(line)
        return [f[1:-1].strip() if f.startswith('"') and f.endswith('"') else f for f in fields]
    limit = csv.field_size_limit(max(len(line) + 1, 131072))  # a corrupt export's huge cell
    try:
        fields = next(csv.reader([line], delimiter=delimiter, skipinitialspace=True))
    finally:
        csv.field_size_limit(limit)
    return [c.strip() for c in fields]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _units_row(fields) -> bool:
    """A row of units: no field reads as a number (blank fields allowed)."""
    return any(f for f in fields) and not any(_is_number(f) for f in fields if f)


def _strip_brackets(unit: str) -> str:
    unit = unit.strip()
    if len(unit) >= 2 and unit[0] + unit[-1] in ("[]", "()"):
        unit = unit[1:-1].strip()
    return unit


def _header(path, lines):
    """Metadata lines, then the index of the header line."""
    metadata, k = {}, 0
    while k < len(lines) and (not lines[k].strip() or lines[k].lstrip().startswith("#")):
        m = _METADATA.match(lines[k])
        if m:
            metadata[m["key"].strip().lower()] = (m["value"], m["unit"])
        k += 1
    if k == len(lines):
        raise InputError(path, "no header row (only comment or blank lines)", where="row 1")
    return metadata, k


def _is_trailer(lines, k, n_fields, delimiter) -> bool:
    """Line k (wrong field count) is a trailer: its first field is not a number and no
    line after it is a data row."""
    first = (_split(lines[k], delimiter) or [""])[0]
    if _is_number(first):
        return False
    for line in lines[k + 1 :]:
        if line.strip() and not line.lstrip().startswith("#"):
            fields = _split(line, delimiter)
            if len(fields) == n_fields and _is_number(fields[0]):
                return False
    return True


def read_export_table(path, header_rows: int | None = None) -> ExportTable:
    """The fields of a text table file.

    Parameters
    ----------
    path : str or Path
        The file.
    header_rows : int, optional
        1 (names only) or 2 (names, then units); default detected.

    Returns
    -------
    ExportTable
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(path, f"cannot read: {exc.strerror}") from None
    text, encoding = decode(path, data)
    lines = _LINE_END.split(text)
    while lines and not lines[-1].strip():
        lines.pop()  # the end of the last line is not a blank line
    metadata, k = _header(path, lines)
    delimiter = _delimiter(lines[k])
    names = _split(lines[k], delimiter)
    n = len(names)
    start, units = k + 1, None
    if header_rows is None:
        while start < len(lines) and not lines[start].strip():
            start += 1
        candidate = _split(lines[start], delimiter) if start < len(lines) else []
        header_rows = 2 if candidate and _units_row(candidate) else 1
    if header_rows == 2:
        if start >= len(lines):
            raise InputError(path, "no units row under the names", where=f"row {k + 1}")
        units = [_strip_brackets(u) for u in _split(lines[start], delimiter)]
        units += [""] * (n - len(units))  # a spreadsheet's units row may end early
        if len(units) != n:
            raise InputError(
                path,
                f"units row has {len(units)} fields where the header has {n}",
                where=f"row {start + 1}",
            )
        start += 1
    cells, rows, skipped, trailer = [], [], 0, 0
    for j in range(start, len(lines)):
        line = lines[j]
        if not line.strip() or line.lstrip().startswith("#"):
            skipped += 1
            continue
        fields = _split(line, delimiter)
        if len(fields) != n:
            if _is_trailer(lines, j, n, delimiter):
                trailer = sum(1 for s in lines[j:] if s.strip())
                break
            raise InputError(
                path, f"{len(fields)} fields where the header has {n}", where=f"row {j + 1}"
            )
        cells.append(fields)
        rows.append(j + 1)
    if not cells:
        raise InputError(path, "no data rows below the header", where=f"row {start}")
    layout = {
        "encoding": encoding,
        "delimiter": {"\t": "tab", "aligned": "whitespace"}.get(delimiter, delimiter),
        "header_rows": header_rows,
        "skipped_lines": skipped,
        "trailer_lines": trailer,
    }
    return ExportTable(str(path), names, units, cells, np.asarray(rows), metadata, layout)
