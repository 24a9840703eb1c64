"""Benchmark: ingest -> master curve -> spectrum -> Prony -> DMA sweep on the shipped data.

Times the package calls the workflow's scripts make (no Snakemake start-up), best and
median of several repeats, and prints one line per stage. Target: under 5 s in total on a
2-core machine.

    .venv/bin/python benchmarks/bench_identification.py [--repeats 5] [--config config.yaml]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import yaml  # noqa: E402

from smpvisco.identification import (
    dma,
    spectrum,  # noqa: E402
)
from smpvisco.identification.ingest import load_dataset, read_temperature_sweep  # noqa: E402
from smpvisco.identification.prony import equilibrium_modulus, prony_from_config  # noqa: E402
from smpvisco.identification.tts import shift_segments  # noqa: E402


def run_once(cfg) -> dict[str, float]:
    timings = {}
    start = time.perf_counter()

    def lap(name):
        nonlocal start
        now = time.perf_counter()
        timings[name] = now - start
        start = now

    data, ingest = cfg["dataset"], cfg["ingest"]
    frame, _ = load_dataset(data["path"], data["format"], {**data, **ingest})
    lap("ingest")
    shifted = shift_segments(frame, **cfg["mastercurve"])
    lap("shift + fits")
    master = shifted.master_curve
    lt, lE = master["log10_t_reduced"].to_numpy(), master["log10_E"].to_numpy()
    sp_cfg = cfg["spectrum"]
    poly = spectrum.fit_log_polynomial(lt, lE, sp_cfg["polynomial_order"])
    E_eq = equilibrium_modulus(cfg["prony"]["E_eq_rule"], lE, poly)
    ss = spectrum.schwarzl_staverman_spectrum(
        poly, E_eq, sp_cfg["grid_points_per_decade"], sp_cfg["ss_method"]
    )
    nnls, _ = spectrum.nnls_spectrum(
        lt, lE, E_eq, points_per_decade=sp_cfg["nnls_points_per_decade"]
    )
    spectrum.compare_routes(ss, nnls, lt, lE)
    lap("spectrum (eq. 5 + NNLS)")
    fit = prony_from_config(
        lt, lE, shifted.shift_function, cfg["mastercurve"]["T_ref"], cfg["prony"], sp_cfg, poly=poly
    )
    lap("prony")
    d = cfg["dma"]
    grid = (d["frequency_hz"], d["T_min"], d["T_max"], d["dT"])
    discrete = dma.sweep(fit.series, *grid)
    smoothed = dma.sweep(fit.series, *grid, cell_average=True)
    dma.transition_metrics(smoothed)
    dma.compare_to_measured(smoothed, read_temperature_sweep(data["temperature_sweep"]))
    dma.transition_metrics(discrete)
    lap("dma sweep")
    return timings


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--config", default="config.yaml")
    args = parser.parse_args(argv)
    cfg = yaml.safe_load(open(args.config))
    runs = [run_once(cfg) for _ in range(args.repeats)]
    print(f"identification chain on {cfg['dataset']['path']} ({args.repeats} repeats)")
    print(f"{'stage':28s} {'best [s]':>9s} {'median [s]':>11s}")
    for stage in runs[0]:
        values = [r[stage] for r in runs]
        print(f"{stage:28s} {min(values):9.3f} {statistics.median(values):11.3f}")
    totals = [sum(r.values()) for r in runs]
    print(f"{'total':28s} {min(totals):9.3f} {statistics.median(totals):11.3f}   (target < 5 s)")


if __name__ == "__main__":
    main()
