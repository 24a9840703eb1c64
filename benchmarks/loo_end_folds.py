"""Benchmark: can the time-domain leave-one-isotherm-out folds it skips be made as end folds?

On the virtual Nafion, leaving out an interior segment often leaves its neighbours with no
modulus in common, and ``coverage_real`` skips the fold. Such a fold can still be made on the
side of the chain that holds T_ref: that side alone is identified, and the left-out segment,
now its end, is predicted by extrapolating the shift law one isotherm beyond the data
(:func:`smpvisco.analysis.uncertainty.coverage_real.hold_out` on that side plus the segment).
This script makes them and prints the 90 % band's coverage of the ordinary folds, of these
end folds and of both, as :func:`~smpvisco.analysis.uncertainty.coverage_real.coverage_summary`
counts them. An end fold measures extrapolation, which the band (the law's interpolating
leave-one-out RMS) is not built for.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/loo_end_folds.py [--config config.yaml]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_identification import ROOT, _ingest, load_config  # noqa: E402

from smpvisco.analysis.uncertainty.coverage_real import coverage_summary, hold_out  # noqa: E402
from smpvisco.core.errors import InputError  # noqa: E402


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=ROOT / "config.yaml")
    args = parser.parse_args(argv)
    cfg = load_config(args.config)
    dataset_format = cfg["dataset"]["format"]
    frame = _ingest(cfg)
    T_ref = float(cfg["mastercurve"]["T_ref"])
    temperatures = frame.groupby("segment")["temperature_C"].mean().sort_values()
    start = time.process_time()
    folds, end_folds, failed = [], [], {}
    for label, T in temperatures.items():
        try:
            folds.append(hold_out(frame, label, cfg, dataset_format))
            continue
        except InputError:
            pass
        # the side of the chain that holds T_ref, with the left-out segment at its end
        T_all = frame["temperature_C"]
        side = frame[T_all >= T - 0.5] if T_ref > T else frame[T_all <= T + 0.5]
        try:
            end_folds.append(hold_out(side, label, cfg, dataset_format))
        except InputError as exc:
            failed[f"{label} ({T:.0f} degC)"] = str(exc).split(";")[0]
    cpu = time.process_time() - start
    print(
        f"{len(temperatures)} isotherms: {len(folds)} ordinary folds, "
        f"{len(end_folds) + len(failed)} skipped, of which {len(end_folds)} made as end "
        f"folds; {cpu:.0f} s CPU"
    )
    for name, why in failed.items():
        print(f"  end fold {name} not made: {why}")
    for name, chosen in (("ordinary", folds), ("end", end_folds), ("both", folds + end_folds)):
        if not chosen:
            continue
        entry = coverage_summary(chosen)["90"]["all"]
        lo, hi = entry["interval_isotherms"]
        print(
            f"{name} folds: {entry['inside']}/{entry['points']} points inside the 90 % band, "
            f"coverage {entry['coverage']:.3f} (isotherm-resampled interval {lo:.3f}-{hi:.3f})"
        )


if __name__ == "__main__":
    main()
