"""Benchmark: pyvisco 2.1.3 and this package identifying the same Eplexor sweeps, CPU time.

Both run in this one process, alternated (pyvisco, ours, pyvisco, ours, ...) ``--repeats``
times each after one uncounted run of each (imports, caches), and the ratios are taken
within the run, pair by pair (the machine's load changes between runs and within one).
pyvisco's chain is the one its notebook runs on raw frequency data: read the Eplexor export
(``load.Eplexor_raw``), shift factors and master curve (``master.get_aT``, ``get_curve``),
WLF and polynomial shift laws, the Prony fit on its default grid (``prony.discretize``,
``prony.fit``) and the reduction of the number of terms (``opt.nprony``). Two ratios are
printed: against pyvisco's whole chain (its ``opt.nprony`` counted as the counterpart of
our ``n_terms: auto``) and against its chain without ``opt.nprony`` (the reading hardest
for us). Ours is the chain of
benchmarks/bench_identification.py up to the card (ingest, shift and law fits, spectrum,
card with its N), on ``--config`` (default benchmarks/config.pyvisco_eplexor.yaml); the DMA
sweep, which pyvisco does not do, is left out. pyvisco is a benchmark-only requirement
(requirements-bench.txt), as FElupe is.

Besides the times it prints both programs' shift factors side by side. ``--write-factors
FILE`` writes pyvisco's factors (``T, log_aT``, then a units row ``C,-``) to FILE:
tests/data/pyvisco/freq_Eplexor_raw__pyvisco_get_aT.csv is that output, which
tests/test_pyvisco_shift.py compares our factors with (and checks against pyvisco itself
where it is installed) and the pyvisco test configs name as their independent factors.

    .venv/bin/python benchmarks/bench_pyvisco.py [--repeats 3] [--config FILE]
        [--write-factors FILE]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import statistics
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_identification import load_config, run_once  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EPLEXOR = ROOT / "tests" / "data" / "pyvisco" / "freq_Eplexor_raw.xls"
T_REF = -5.0


def pyvisco_once(path=EPLEXOR, T_ref=T_REF):
    """pyvisco's chain on the file: (CPU seconds per stage, its shift factors)."""
    import matplotlib

    matplotlib.use("Agg")
    from pyvisco import load, master, opt, prony, shift

    timings, start = {}, time.process_time()

    def lap(name):
        nonlocal start
        now = time.process_time()
        timings[name] = now - start
        start = now

    quiet = io.StringIO()
    with warnings.catch_warnings(), contextlib.redirect_stdout(quiet):
        warnings.simplefilter("ignore")
        df_raw, _, _ = load.Eplexor_raw(load.file(str(path)), "E")
        lap("read")
        df_aT, _ = master.get_aT(df_raw, T_ref)
        df_master = master.get_curve(df_raw, df_aT, T_ref)
        lap("shift")
        shift.fit_WLF(df_master.RefT, df_aT)
        shift.fit_poly(df_aT)
        df_master = master.smooth(df_master, 1)
        series, _ = prony.fit(prony.discretize(df_master, "round"), df_master, opt=False)
        lap("laws + Prony fit")
        opt.nprony(df_master, series, window="min", opt=1.5)
        lap("N reduction (opt.nprony)")
    return timings, df_aT


def ours_once(cfg):
    return run_once(cfg, clock=time.process_time, sweep=False)


def _table(name, runs):
    print(f"{name}")
    print(f"  {'stage':32s} {'best [s]':>9s} {'median [s]':>11s}")
    for stage in runs[0]:
        values = [r[stage] for r in runs]
        print(f"  {stage:32s} {min(values):9.3f} {statistics.median(values):11.3f}")
    totals = [sum(r.values()) for r in runs]
    print(f"  {'total':32s} {min(totals):9.3f} {statistics.median(totals):11.3f}")


NPRONY = "N reduction (opt.nprony)"


def _ratios(theirs, ours) -> None:
    """pyvisco / ours, with and without opt.nprony: the median of the per-pair ratios, and
    the ratio of the two programs' fastest runs (each at its best)."""
    print("\nratio pyvisco / ours (median of the per-pair ratios; target >= 5 x)")
    ours_total = [sum(r.values()) for r in ours]
    for label, keep in (
        ("pyvisco whole chain (with opt.nprony)", lambda stage: True),
        ("pyvisco without opt.nprony", lambda stage: stage != NPRONY),
    ):
        totals = [sum(v for k, v in r.items() if keep(k)) for r in theirs]
        ratios = [a / b for a, b in zip(totals, ours_total, strict=True)]
        print(
            f"  {label:40s} {statistics.median(ratios):5.1f} x"
            f"  (range {min(ratios):.1f}-{max(ratios):.1f};"
            f" best against best {min(totals) / min(ours_total):.1f} x)"
        )


def _factors(cfg, pyvisco_factors):
    from bench_identification import _ingest

    from smpvisco.identification.shift.by_format import shift_by_format

    frame = _ingest(cfg)
    ours = shift_by_format(frame, "frequency", cfg["mastercurve"])["factors"]
    print("\nshift factors at T_ref = -5 degC (log10 aT; ours at the sweep's mean temperature)")
    print(f"  {'T ours [degC]':>14s} {'ours':>9s} {'T pyvisco':>10s} {'pyvisco':>9s}")
    theirs = pyvisco_factors.sort_values("T").reset_index(drop=True)
    for k, row in ours.sort_values("temperature_C").reset_index(drop=True).iterrows():
        tp, lp = (theirs.loc[k, "T"], theirs.loc[k, "log_aT"]) if k < len(theirs) else ("", "")
        print(f"  {row.temperature_C:14.2f} {row.log10_aT:9.3f} {tp:>10} {lp:9.3f}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--config", default=str(ROOT / "benchmarks/config.pyvisco_eplexor.yaml"))
    parser.add_argument("--write-factors", default=None, help="write pyvisco's factors here")
    args = parser.parse_args(argv)
    cfg = load_config(args.config)
    import pyvisco

    pyvisco_once()  # uncounted: imports and first-call costs of both programs
    ours_once(cfg)
    theirs, ours, factors = [], [], None
    for _ in range(args.repeats):
        timing, factors = pyvisco_once()
        theirs.append(timing)
        ours.append(ours_once(cfg))
    print(
        f"pyvisco {pyvisco.__version__} on {EPLEXOR.name}, smpvisco on "
        f"{cfg['dataset']['path']}, CPU time, {args.repeats} alternated repeats"
    )
    _table(f"pyvisco {pyvisco.__version__}", theirs)
    _table(f"smpvisco ({Path(args.config).name})", ours)
    _ratios(theirs, ours)
    _factors(cfg, factors)
    if args.write_factors:
        # a units row under the names, as pyvisco's own factor files have: the workflow's
        # reader takes the temperature unit from it (evaluation.independent_shift_factors)
        with open(args.write_factors, "w", encoding="utf-8", newline="") as out:
            out.write("T,log_aT\nC,-\n")
            factors[["T", "log_aT"]].to_csv(out, index=False, header=False, float_format="%.6f")


if __name__ == "__main__":
    main()
