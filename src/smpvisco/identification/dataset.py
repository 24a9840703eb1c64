"""A relaxation dataset read and prepared: segment CSVs or long tables -> ``segments.csv``.

:func:`load_dataset` reads each file (:mod:`smpvisco.identification.formats.segments`,
:mod:`smpvisco.identification.formats.long_table`) and prepares its segments
(:mod:`smpvisco.identification.segments`) before it reads the next, so memory holds one
file's samples, not the dataset's; the problems found are raised together, in the order a
read of the whole dataset first would raise them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.long_table import read_long_table
from smpvisco.identification.formats.segments import RawSegment, read_segment_csv
from smpvisco.identification.formats.table import CHUNK_ROWS
from smpvisco.identification.segments import (
    IngestOptions,
    across_and_assemble,
    check_ingest_options,
    check_trim,
    prepare_one,
    processing_options,
    raise_collected,
)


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
        raise_collected(self.unreadable, source)
        raise_collected(self.repeated_ids, "dataset")
        check_trim(opts, self.any_rise)
        raise_collected(self.segments, "segments")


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
                    prepared.append(prepare_one(seg, opts, chunk_rows))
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
    check_ingest_options(opts)
    if format not in ("segments", "long"):
        raise InputError("dataset", f"unknown format {format!r}, expected 'segments' or 'long'")
    files = _resolve_files(paths_or_dir, opts.pattern)
    source = paths_or_dir if isinstance(paths_or_dir, str | Path) else "dataset"
    opts = processing_options(opts)
    prepared, problems = _read_and_prepare(files, format, opts, chunk_rows)
    problems.raise_first(source, opts)
    frame, report = across_and_assemble(prepared, opts)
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
