"""Snakemake adapter: one batch of bootstrap replicates through the identification chain."""

import json

import pandas as pd

from smpvisco.analysis.bootstrap import PredictionGrid, run_replicates
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.master_input import temperature_range

with pipeline_step(snakemake) as log:
    u = snakemake.params.uncertainty
    config = snakemake.params.identification
    segments = pd.read_csv(snakemake.input.segments)
    with open(snakemake.input.report) as handle:
        report = json.load(handle)
    master = pd.read_csv(snakemake.input.master_curve)["log10_t_reduced"]
    # dma.T_min/T_max null: the measured range, as predict_dma_sweep takes it
    T_min, T_max = temperature_range(config["dma"], segments["temperature_C"])
    config = {**config, "dma": {**config["dma"], "T_min": T_min, "T_max": T_max}}
    grid = PredictionGrid.from_config(config, (master.min(), master.max()))
    batch = int(snakemake.wildcards.batch)
    first = batch * u["replicates_per_job"]
    indices = range(first, min(first + u["replicates_per_job"], u["replicates"]))
    replicates = run_replicates(segments, report, config, grid, indices, seed=u["seed"])
    log.info("replicates %d..%d identified", indices.start, indices.stop - 1)
    atomic_write_json(
        snakemake.output.replicates, {"grid": grid.to_dict(), "replicates": replicates}
    )
