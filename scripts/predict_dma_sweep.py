"""Snakemake adapter: Prony series -> E', E'', tan d at one frequency (eq. 11); transition."""

import pandas as pd

from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification import dma
from smpvisco.identification.dma import temperature_range
from smpvisco.identification.formats.temperature_sweep import read_temperature_sweep
from smpvisco.identification.prony import PronySeries

with pipeline_step(snakemake) as log:
    cfg = snakemake.params.dma
    series = PronySeries.load_json(snakemake.input.prony)
    factors = pd.read_csv(snakemake.input.shift_factors)
    T_min, T_max = temperature_range(cfg, factors["temperature_C"])
    log.info("DMA sweep %.4g..%.4g degC", T_min, T_max)
    grid = (cfg["frequency_hz"], T_min, T_max, cfg["dT"])
    discrete = dma.sweep(series, *grid)
    smoothed = dma.sweep(series, *grid, cell_average=True)
    frame = discrete.join(smoothed.drop(columns="temperature_C").add_suffix("_cell_averaged"))
    transition = dma.transition_metrics(
        smoothed if cfg["cell_average"] else discrete,
        fraction=cfg["transition_fraction"],
        min_prominence=cfg["min_prominence"],
    )
    metrics = {
        "T_min": T_min,
        "T_max": T_max,
        "transition": transition,
        "transition_discrete": dma.transition_metrics(
            discrete, fraction=cfg["transition_fraction"], min_prominence=cfg["min_prominence"]
        ),
    }
    if snakemake.input.measured:
        measured = read_temperature_sweep(snakemake.input.measured)
        metrics["versus_measured"] = dma.compare_to_measured(
            smoothed if cfg["cell_average"] else discrete, measured
        )
        metrics["versus_measured_discrete"] = dma.compare_to_measured(discrete, measured)
        for key in ("versus_measured", "versus_measured_discrete"):
            m = metrics[key]
            m["tan_delta_peak_difference_C"] = (
                m["predicted_tan_delta_peak_C"] - m["measured_tan_delta_peak_C"]
            )
        log.info("E' vs measured: %s", metrics["versus_measured"])
    atomic_write_csv(snakemake.output.sweep, frame)
    atomic_write_json(snakemake.output.metrics, metrics)
