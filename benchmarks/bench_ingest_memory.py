"""Benchmark: peak memory and time of ingesting one large segment CSV.

Writes a valid segment file of ``--rows`` samples (3 M rows is about 108 MB, a long record
at a high sampling rate), then reads and prepares it in a fresh Python process and prints
the file size, the peak resident set size of that process above its size after the
imports, their ratio (the target is below 3) and the wall time.

    .venv/bin/python benchmarks/bench_ingest_memory.py [--rows 3000000]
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
    import resource, sys, time
    from smpvisco.identification.ingest import prepare_segments, read_segment_csv

    def rss_mb():
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    base = rss_mb()
    start = time.perf_counter()
    frame, report = prepare_segments([read_segment_csv(sys.argv[1])], min_points=5)
    print(base, rss_mb(), time.perf_counter() - start, len(frame))
    """
)


def write_segment(path: Path, rows: int) -> None:
    """A 1 s rise to 0.4 % strain, then a power-law relaxation, at a constant sampling."""
    t = np.arange(1, rows + 1) * (1000.0 / rows) + 0.0
    strain = 0.4 * np.clip(t / 1.0, 0.0, 1.0)
    stress = 10.0 * np.maximum(t, 1.0) ** -0.2 * strain / 0.4
    temperature = 120.0 + 0.01 * np.sin(t)
    with open(path, "w") as handle:
        handle.write(
            "# format: smpvisco-dma-segment/1\n# segment: 1\n# rise_time [s]: 1\n"
            "time [s],temperature [degC],strain [%],stress [MPa]\n"
        )
        block = 200_000
        for k in range(0, rows, block):
            s = slice(k, k + block)
            np.savetxt(
                handle,
                np.column_stack([t[s], temperature[s], strain[s], stress[s]]),
                fmt=["%.6f", "%.4f", "%.5f", "%.8g"],
                delimiter=",",
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=3_000_000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "large.csv"
        write_segment(path, args.rows)
        size_mb = path.stat().st_size / 2**20
        out = subprocess.run(
            [sys.executable, "-c", CHILD, str(path)], capture_output=True, text=True, check=True
        )
        base, peak, wall, n = out.stdout.split()
    added = float(peak) - float(base)
    print(
        f"ingest of {args.rows} rows ({size_mb:.1f} MB): peak RSS {float(peak):.0f} MB "
        f"({float(base):.0f} MB after imports, +{added:.0f} MB = {added / size_mb:.2f} x the "
        f"file; total {float(peak) / size_mb:.2f} x), {float(wall):.1f} s, {n} resampled points"
    )


if __name__ == "__main__":
    main()
