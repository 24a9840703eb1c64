"""Benchmark: peak memory and time of ingesting one large input file.

Writes a valid file of ``--rows`` samples (a segment CSV of 3 M rows is about 108 MB, a
long record at a high sampling rate; ``--format long`` writes the same samples as a long
table of two segments; ``--comments`` puts a comment line after every 200 000 rows of a
segment file, as operator notes), then reads and prepares it in a fresh Python process
and prints the file size, the peak resident set size of that process (interpreter and
imports included; the target is below 3 x the file), the part above its size after the
imports, both per MB of input, and the wall and CPU time.

The peak is the kernel's high-water mark of the child's own memory (``VmHWM``).
``getrusage(RUSAGE_SELF).ru_maxrss`` is not used: on Linux it carries the peak of the
parent over ``exec``, so it reads the benchmark's own size when that is the larger.

    .venv/bin/python benchmarks/bench_ingest_memory.py [--rows 3000000] [--format long]
        [--comments]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np

CHILD = textwrap.dedent(
    """
    import sys, time
    from smpvisco.identification.formats.long_table import read_long_table
    from smpvisco.identification.formats.segments import read_segment_csv
    from smpvisco.identification.segments import prepare_segments

    def status_mb(key):
        with open("/proc/self/status") as handle:
            for line in handle:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) / 1024

    base = status_mb("VmHWM")
    wall, cpu = time.perf_counter(), time.process_time()
    if sys.argv[2] == "segments":
        segments = [read_segment_csv(sys.argv[1])]
    else:
        segments = read_long_table(sys.argv[1])
    frame, report = prepare_segments(segments, min_points=5)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(base, status_mb("VmHWM"), wall, cpu, len(frame))
    """
)

BLOCK = 200_000


def _samples(rows: int, start: int, stop: int):
    """A 1 s rise to 0.4 % strain, then a power-law relaxation, at a constant sampling."""
    t = np.arange(start + 1, stop + 1) * (1000.0 / rows)
    strain = 0.4 * np.clip(t / 1.0, 0.0, 1.0)
    stress = 10.0 * np.maximum(t, 1.0) ** -0.2 * strain / 0.4
    temperature = 120.0 + 0.01 * np.sin(t)
    return t, temperature, strain, stress


def write_segment(path: Path, rows: int, comments: bool = False) -> None:
    """One segment CSV, written block by block (the benchmark itself stays small)."""
    with open(path, "w") as handle:
        handle.write(
            "# format: smpvisco-dma-segment/1\n# segment: 1\n# rise_time [s]: 1\n"
            "time [s],temperature [degC],strain [%],stress [MPa]\n"
        )
        for k in range(0, rows, BLOCK):
            np.savetxt(
                handle,
                np.column_stack(_samples(rows, k, min(k + BLOCK, rows))),
                fmt=["%.6f", "%.4f", "%.5f", "%.8g"],
                delimiter=",",
            )
            if comments:
                handle.write(f"# operator note after row {min(k + BLOCK, rows)}, all well\n")


def write_long(path: Path, rows: int) -> None:
    """The hold of the same record as a long table: segments 1 and 2 alternate by row
    (10 degC apart), so every segment is spread over the whole file."""
    with open(path, "w") as handle:
        handle.write("segment,time [s],modulus [MPa],temperature [degC]\n")
        for k in range(0, rows, BLOCK):
            t, temperature, strain, stress = _samples(rows, k, min(k + BLOCK, rows))
            segment = 1 + np.arange(k, k + t.size) % 2
            modulus = np.where(segment == 1, 1.0, 0.5) * stress / 0.004
            table = np.column_stack([segment, t, modulus, temperature + 10 * (segment - 1)])
            np.savetxt(handle, table, fmt=["%d", "%.6f", "%.8g", "%.4f"], delimiter=",")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=3_000_000)
    parser.add_argument("--format", choices=("segments", "long"), default="segments")
    parser.add_argument("--comments", action="store_true", help="comment lines in the data")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "large.csv"
        if args.format == "segments":
            write_segment(path, args.rows, args.comments)
        else:
            write_long(path, args.rows)
        size_mb = path.stat().st_size / 2**20
        out = subprocess.run(
            [sys.executable, "-c", CHILD, str(path), args.format],
            capture_output=True,
            text=True,
            check=True,
        )
    base, peak, wall, cpu, n = (float(x) for x in out.stdout.split())
    added = peak - base
    print(
        f"ingest of a {args.format} file of {args.rows} rows"
        f"{' with comment lines' if args.comments else ''} ({size_mb:.1f} MB): "
        f"peak RSS {peak:.0f} MB = {peak / size_mb:.2f} MB per MB of input (target < 3); "
        f"{base:.0f} MB after the imports, +{added:.0f} MB = {added / size_mb:.2f} MB per MB; "
        f"wall {wall:.1f} s, CPU {cpu:.1f} s, {n:.0f} resampled points"
    )


if __name__ == "__main__":
    main()
