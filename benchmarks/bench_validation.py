"""Benchmark: the cost of the readers' shared validation on the shipped data.

Runs what a run checks before its first job (``validate_run_inputs``: every input read by
its reader) on each shipped dataset and on pyvisco's example files, and prints the CPU time
of the whole check and of the shared validation inside it: the functions of
``smpvisco.identification.formats.checks`` (repeated axes, ranges and jumps, set points,
isotherms, shift factors) and the segment reader's checks built on them (rise time against
the metadata, jumps in the hold, pre-trigger rows), each counted once where one calls
another. Target: the shared validation under 1 s per dataset.

    .venv/bin/python benchmarks/bench_validation.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import copy
import functools
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import yaml  # noqa: E402
from snakemake.utils import validate  # noqa: E402

from smpvisco.analysis.checks.inputs import validate_run_inputs  # noqa: E402
from smpvisco.identification.formats import checks  # noqa: E402
from smpvisco.identification.formats import segments as segment_csv  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = str(ROOT / "workflow/schemas/config.schema.yaml")
CONFIGS = (
    "config.yaml",
    "tests/config.virtual_acrylate.yaml",
    "tests/config.virtual_wlf.yaml",
    "tests/config.virtual_wlf_master.yaml",
    "tests/config.virtual_nafion_frequency.yaml",
    "tests/config.pyvisco_eplexor.yaml",
    "tests/config.pyvisco_user_raw.yaml",
    "tests/config.pyvisco_user_master.yaml",
)


class _Clock:
    """CPU time spent in the wrapped functions, outermost calls only."""

    def __init__(self):
        self.seconds, self.depth = 0.0, 0

    def wrap(self, fn):
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            self.depth += 1
            start = time.process_time() if self.depth == 1 else None
            try:
                return fn(*args, **kwargs)
            finally:
                if start is not None:
                    self.seconds += time.process_time() - start
                self.depth -= 1

        return timed


def _install(clock: _Clock) -> None:
    for name in dir(checks):
        if name.startswith("check_"):
            setattr(checks, name, clock.wrap(getattr(checks, name)))
    for name in ("_check_rise_against_metadata", "_check_hold_jumps", "_drop_pre_trigger"):
        setattr(segment_csv, name, clock.wrap(getattr(segment_csv, name)))


def _merged(base: dict, overlay: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in overlay.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merged(out[key], value)
        else:
            out[key] = value
    return out


def _config(name: str) -> dict:
    overlay = yaml.safe_load((ROOT / name).read_text())
    base = yaml.safe_load((ROOT / "config.yaml").read_text())
    config = overlay if overlay.get("base", "config.yaml") is None else _merged(base, overlay)
    config.pop("base", None)
    validate(config, schema=SCHEMA)
    for section, key in (
        ("dataset", "path"),
        ("dataset", "temperature_sweep"),
        ("dataset", "shift_factors"),
        ("evaluation", "truth"),
    ):
        value = (config.get(section) or {}).get(key)
        if value:
            config[section][key] = str(ROOT / value)
    return config


def _files(config: dict) -> list[str]:
    path = Path(config["dataset"]["path"])
    if path.is_file():
        return [str(path)]
    return [str(p) for p in sorted(path.glob(config["dataset"].get("pattern", "*.csv")))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    clock = _Clock()
    _install(clock)
    print(f"{'dataset':44s} {'inputs checked (s CPU)':>24s} {'shared validation (s CPU)':>27s}")
    worst = 0.0
    for name in CONFIGS:
        config = _config(name)
        totals, shared = [], []
        for _ in range(args.repeats):
            clock.seconds = 0.0
            start = time.process_time()
            validate_run_inputs(
                config,
                _files(config)
                if config["dataset"]["format"] in ("frequency", "master_curve")
                else None,
            )
            totals.append(time.process_time() - start)
            shared.append(clock.seconds)
        worst = max(worst, min(shared))
        print(f"{name:44s} {min(totals):24.3f} {min(shared):27.4f}")
    print(f"largest shared validation: {worst:.4f} s CPU (target < 1 s); best of {args.repeats}")


if __name__ == "__main__":
    main()
