"""Snakemake adapter: Prony series -> E', E'', tan d at one frequency (eq. 11); transition."""

import pandas as pd

from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.formats.temperature_sweep import read_temperature_sweep
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.steps.sweep import sweep as sweep_step

with pipeline_step(snakemake) as log:
    series = PronySeries.load_json(snakemake.input.prony)
    factors = pd.read_csv(snakemake.input.shift_factors)
    measured = snakemake.input.measured
    result = sweep_step(
        series,
        factors["temperature_C"],
        snakemake.params.dma,
        read_temperature_sweep(measured) if measured else None,
    )
    log.info("DMA sweep %.4g..%.4g degC", result.metrics["T_min"], result.metrics["T_max"])
    if measured:
        log.info("E' vs measured: %s", result.metrics["versus_measured"])
    result.write(snakemake.output)
