"""Benchmark: ingest -> master curve -> spectrum -> Prony -> DMA sweep on any config.

Times the package calls the workflow's scripts make (no Snakemake start-up), best and
median of several repeats, and prints one line per stage. ``--config`` takes a full config
or an overlay (like the ``tests/config.*.yaml`` examples), merged on ``config.yaml`` as
``snakemake --configfile`` does (not under a config that says ``base: null``), with the
schema's defaults; every input format runs (segments, long, master_curve, frequency).
Target: under 5 s in total on a 2-core machine for the shipped data.

    .venv/bin/python benchmarks/bench_identification.py [--repeats 5] [--config FILE]
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import yaml  # noqa: E402

from smpvisco.identification import dma, spectrum  # noqa: E402
from smpvisco.identification.card_choice import card_from_config  # noqa: E402
from smpvisco.identification.dma import temperature_range
from smpvisco.identification.formats.temperature_sweep import read_temperature_sweep  # noqa: E402
from smpvisco.identification.raw_files import raw_files
from smpvisco.identification.shift.by_format import shift_by_format
from smpvisco.identification.shift.function import ShiftFunction  # noqa: E402
from smpvisco.identification.staircase import equilibrium_modulus  # noqa: E402
from smpvisco.identification.steps.ingest import ingest as ingest_step
from smpvisco.identification.steps.shift import shift as shift_step

ROOT = Path(__file__).resolve().parents[1]


def merged(base: dict, overlay: dict) -> dict:
    """``overlay`` merged into ``base`` key by key (nested mappings merged, others replaced)."""
    out = copy.deepcopy(base)
    for key, value in overlay.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out


def load_config(path) -> dict:
    """The config the Snakefile sees: ``path`` merged over config.yaml (unless it says
    ``base: null``), validated against the schema (which fills the defaults) and completed
    (smpvisco.core.config_rules.complete_config)."""
    from snakemake.utils import validate

    from smpvisco.core.config_rules import complete_config

    overlay = yaml.safe_load(open(path)) or {}
    cfg = {}
    if overlay.get("base", "config.yaml") is not None:
        cfg = yaml.safe_load(open(ROOT / "config.yaml"))
    if Path(path).resolve() != (ROOT / "config.yaml").resolve():
        cfg = merged(cfg, overlay)
    validate(cfg, schema=str(ROOT / "workflow/schemas/config.schema.yaml"))
    return complete_config(cfg)


def _ingest(cfg):
    """The ingested frame of the workflow's ingest step on the config's raw files."""
    return ingest_step(raw_files(cfg["dataset"]), cfg["dataset"], cfg["ingest"]).frame


def ingested_and_shifted(cfg):
    """The workflow's ingest and shift steps on the config: ``(frame, ShiftedData)``."""
    frame = _ingest(cfg)
    dataset = cfg["dataset"]
    shifted = shift_step(
        frame, dataset["format"], cfg["mastercurve"], shift_factors=dataset.get("shift_factors")
    )
    return frame, shifted


def run_once(cfg, clock=time.perf_counter, sweep=True) -> dict[str, float]:
    """Seconds per stage by ``clock`` (wall by default); ``sweep=False`` stops after the card."""
    timings = {}
    start = clock()

    def lap(name):
        nonlocal start
        now = clock()
        timings[name] = now - start
        start = now

    data = cfg["dataset"]
    frame = _ingest(cfg)
    lap("ingest")
    shifted = shift_by_format(
        frame, data["format"], cfg["mastercurve"], shift_factors=data.get("shift_factors")
    )
    lap("shift + fits")
    master = shifted["master_curve"]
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
    fit = shifted["shift_fit"]
    shift = ShiftFunction.from_dict(fit[fit["selected"]])
    card = card_from_config(
        lt,
        lE,
        shift,
        cfg["mastercurve"]["T_ref"],
        config=cfg,
        poly=poly,
        master_frequency=shifted["master_frequency"],
    )
    lap("prony (both routes, RMS vs N)")
    if not sweep:
        return timings
    d = cfg["dma"]
    T_min, T_max = temperature_range(d, shifted["factors"]["temperature_C"])
    grid = (d["frequency_hz"], T_min, T_max, d["dT"])
    discrete = dma.sweep(card.series, *grid)
    smoothed = dma.sweep(card.series, *grid, cell_average=True)
    dma.transition_metrics(smoothed)
    if data.get("temperature_sweep"):
        dma.compare_to_measured(smoothed, read_temperature_sweep(data["temperature_sweep"]))
    dma.transition_metrics(discrete)
    lap("dma sweep")
    return timings


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--config", default=str(ROOT / "config.yaml"))
    args = parser.parse_args(argv)
    cfg = load_config(args.config)
    runs = [run_once(cfg) for _ in range(args.repeats)]
    print(f"identification chain on {cfg['dataset']['path']} ({args.repeats} repeats)")
    print(f"{'stage':30s} {'best [s]':>9s} {'median [s]':>11s}")
    for stage in runs[0]:
        values = [r[stage] for r in runs]
        print(f"{stage:30s} {min(values):9.3f} {statistics.median(values):11.3f}")
    totals = [sum(r.values()) for r in runs]
    print(f"{'total':30s} {min(totals):9.3f} {statistics.median(totals):11.3f}   (target < 5 s)")


if __name__ == "__main__":
    main()
