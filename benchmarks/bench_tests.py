"""Wall and CPU time of a pytest run, with the machine's load beside them.

Runs ``pytest ARGS`` (default: the whole suite as ``make test`` runs it, ``-n 2 --dist
loadgroup --no-loadscope-reorder``) with make test's environment (one BLAS thread per
process, OpenMP's idle threads asleep: OMP_WAIT_POLICY=PASSIVE), and prints the wall time,
the CPU time of pytest and everything it started (``RUSAGE_CHILDREN``: the xdist
workers, Snakemake and its jobs, Chromium), the load average before and after, and pytest's
table of the slowest tests (``--durations``). CPU time is the figure to compare between runs
on a shared machine; wall time depends on what else runs.

Run:  .venv/bin/python benchmarks/bench_tests.py [--durations N] [-- PYTEST ARGS]
e.g.  .venv/bin/python benchmarks/bench_tests.py -- -p no:xdist tests/test_workflow.py
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PYTEST = str(Path(sys.executable).with_name("pytest"))
MAKE_TEST = ["-n", "2", "--dist", "loadgroup", "--no-loadscope-reorder"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--durations", type=int, default=20, help="slowest tests listed")
    parser.add_argument("pytest_args", nargs="*", help="after --: arguments for pytest")
    args = parser.parse_args()
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    env["OMP_WAIT_POLICY"] = "PASSIVE"  # as make test (Makefile BLAS_ENV)
    command = [PYTEST, "-q", f"--durations={args.durations}", *(args.pytest_args or MAKE_TEST)]
    load_before = os.getloadavg()
    started = time.monotonic()
    result = subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True)
    wall = time.monotonic() - started
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    load_after = os.getloadavg()
    lines = result.stdout.splitlines()
    first = next((i for i, line in enumerate(lines) if "slowest" in line), len(lines))
    print("\n".join(lines[first:]))
    print(f"command: {' '.join(command)}")
    print(f"exit status: {result.returncode}")
    print(f"wall: {wall:.0f} s")
    print(f"CPU (user + sys, pytest and its children): {usage.ru_utime + usage.ru_stime:.0f} s")
    print(f"load average (1/5/15 min) before: {load_before}, after: {load_after}")
    sys.exit(result.returncode)


if __name__ == "__main__":
    main()
