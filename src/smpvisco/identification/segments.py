"""Preparation of raw isothermal DMA stress-relaxation segments (paper Sec. 2.1.1).

Each :class:`~smpvisco.identification.formats.segments.RawSegment` (as the readers give
it, in package units) is validated, trimmed, corrected for the finite strain rise and
log-resampled (:mod:`smpvisco.identification.resample`); every problem raises
:class:`smpvisco.core.errors.InputError` naming the file, the row or column, and the
problem, and all segments are checked before anything is returned.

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

The report gives per segment the per-sample noise, the implied RMS noise of the resampled
points and ``noise_log10E_model``, the noise as the instrument makes it (the bootstrap
draws from it).  Modulus, trim, half-rise shift and binning run chunk by chunk; what a
segment keeps in memory is its four columns and the row numbers; the medians (hold
strain, temperature) partition a copy of one column.

Segment temperature: the mean of its readings; every reading must lie within
``temperature_tolerance`` of the segment median (else the file holds more than one
temperature).  Across segments: no two at the same temperature (within the tolerance),
and neighbours sorted by temperature must have overlapping modulus ranges (otherwise
horizontal shifting between them is impossible).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.segments import RawSegment
from smpvisco.identification.formats.table import CHUNK_ROWS, strictly_ascending
from smpvisco.identification.noise_model import NoiseModel
from smpvisco.identification.resample import LogBins, WholeRecord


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
    ascending = strictly_ascending(t, chunk_rows)
    resampler = (LogBins if ascending else WholeRecord)(opts.points_per_decade)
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


def prepare_one(seg: RawSegment, opts: IngestOptions, chunk_rows: int):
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


def raise_collected(errors: list[InputError], source) -> None:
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
    opts = processing_options(
        IngestOptions(
            trim_rise_times=trim_rise_times,
            min_time_s=min_time_s,
            points_per_decade=points_per_decade,
            min_points=min_points,
            temperature_tolerance_C=temperature_tolerance,
            setpoint_tolerance_C=setpoint_tolerance,
        )
    )
    check_ingest_options(opts)
    raw_segments = list(raw_segments)
    if not raw_segments:
        raise InputError("segments", "no segments to prepare")
    check_trim(opts, any((seg.rise_time_s or 0.0) > 0 for seg in raw_segments))
    errors, prepared = [], []
    for seg in raw_segments:
        try:
            prepared.append(prepare_one(seg, opts, chunk_rows))
        except InputError as exc:
            errors.append(exc)
    raise_collected(errors, "segments")
    return across_and_assemble(prepared, opts)


def processing_options(opts: IngestOptions) -> IngestOptions:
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


def check_trim(opts: IngestOptions, any_rise: bool) -> None:
    if opts.trim_rise_times < 1 and any_rise:
        raise InputError(
            "ingest options",
            f"trim_rise_times = {opts.trim_rise_times} < 1 keeps samples inside the strain rise",
            where="trim_rise_times",
        )


def across_and_assemble(prepared, opts: IngestOptions):
    entries = [p[2] for p in prepared]
    raise_collected(_check_across(entries, opts.temperature_tolerance_C), "segments")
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


def check_ingest_options(opts: IngestOptions) -> None:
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
