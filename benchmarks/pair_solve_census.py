"""Census of the pair solves of the shift chain, against plain Newton, per config.

For each configuration file given (``tests/config.*.yaml``), the workflow's ingest and the
shift by format run twice: with plain Newton (50 steps per overlap, the slope w . dr/dd, no
safeguard: the pair solve before the Brent finish) and with
:func:`smpvisco.identification.shift.pairs.solve_on_overlap`.  It prints how the solves
ended (plain: ``newton`` / ``cap`` / ``slope<=0``; now: ``PairSolve.how``), how many of the
solves plain Newton converged are bit-identical now, the largest change of log10 aT and of
its standard error, and (frequency data) the mean adjacent-isotherm mismatch of log10 E'
and E''.  A changed start (a joint solve starts from the channels' own shifts) changes
the bits of a converged solve too.

    .venv/bin/python benchmarks/pair_solve_census.py pyvisco_eplexor virtual_wlf ...
"""

from __future__ import annotations

import collections
import os
import sys
import warnings
from pathlib import Path

import numpy as np

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_identification import _ingest, load_config  # noqa: E402

from smpvisco.identification.shift import curves, frequency, pairs  # noqa: E402
from smpvisco.identification.shift.by_format import shift_by_format  # noqa: E402
from smpvisco.identification.superposition import adjacent_mismatch, shifted  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def plain_newton(overlap, evaluate, d, step, record):
    """The pair solve without the safeguard; appends (how it ended, d) to ``record``."""
    masks, how = overlap(d), "newton"
    for _ in range(10):
        for _ in range(50):
            r, jac, smooth, _ = evaluate(d, masks)
            slope = float(smooth @ jac)
            if not slope > 0:
                how = "slope<=0"
                break
            delta = float(np.clip(-(smooth @ r) / slope, -step, step))
            d += delta
            if abs(delta) < 1e-13:
                how = "newton"
                break
        else:
            how = "cap"
        new = overlap(d)
        if all(np.array_equal(a, b) for a, b in zip(new, masks, strict=True)):
            break
        masks = new
    record.append((how, d))
    return d, masks


def safeguarded(overlap, evaluate, d, step, record):
    solve = pairs.solve_on_overlap(overlap, evaluate, d, step)
    record.append((solve.how, solve.d))
    return solve


def shift_with(cfg, frame, solver):
    """The shift factors with ``solver`` as the pair solve, and its record of the solves."""
    record = []

    def solve(overlap, evaluate, d, step):
        return solver(overlap, evaluate, d, step, record)

    saved = frequency.solve_on_overlap, curves.solve_on_overlap
    frequency.solve_on_overlap = curves.solve_on_overlap = solve
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pairs.PairSolveWarning)
            data = cfg["dataset"]
            out = shift_by_format(
                frame, data["format"], cfg["mastercurve"], shift_factors=data.get("shift_factors")
            )
    finally:
        frequency.solve_on_overlap, curves.solve_on_overlap = saved
    return out["factors"].sort_values("temperature_C").reset_index(drop=True), record


def mean_mismatch(frame, factors) -> str:
    if "storage_MPa" not in frame:
        return "-"
    by_segment = dict(zip(factors["segment"].astype(str), factors["log10_aT"], strict=True))
    table = adjacent_mismatch(shifted(frame, by_segment))
    return f"E' {table['rms_log10_storage'].mean():.9g}, E'' {table['rms_log10_loss'].mean():.9g}"


def census(name: str) -> None:
    cfg = load_config(ROOT / "tests" / f"config.{name}.yaml")
    frame = _ingest(cfg)
    f0, plain = shift_with(cfg, frame, plain_newton)
    f1, now = shift_with(cfg, frame, safeguarded)
    same = [a[1] == b[1] for a, b in zip(plain, now, strict=True) if a[0] == "newton"]
    dA = np.abs(f0["log10_aT"].to_numpy() - f1["log10_aT"].to_numpy())
    dS = np.abs(f0["log10_aT_std"].to_numpy() - f1["log10_aT_std"].to_numpy())
    print(f"== {name}: {len(plain)} pair solves")
    print(f"   plain Newton: {dict(collections.Counter(h for h, _ in plain))}")
    print(f"   safeguarded:  {dict(collections.Counter(h for h, _ in now))}")
    print(f"   converged by plain Newton: {len(same)}, bit-identical now: {sum(same)}")
    for (h0, d0), (h1, d1) in zip(plain, now, strict=True):
        if h0 != "newton" or h1 != "newton":
            print(f"     plain {h0:9s} d = {d0:.12f}   now {h1:12s} d = {d1:.12f}")
    print(f"   max |change| log10 aT {dA.max():.3g} decades, its std {dS.max():.3g}")
    print(f"   mean adjacent mismatch: plain {mean_mismatch(frame, f0)}")
    print(f"                           now   {mean_mismatch(frame, f1)}")


if __name__ == "__main__":
    for name in sys.argv[1:]:
        census(name)
