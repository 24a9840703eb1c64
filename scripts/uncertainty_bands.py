"""Snakemake adapter: replicate batches -> each card's sweep, noise and total bands, and
their metrics."""

import json

from smpvisco.analysis.bootstrap import (
    PredictionGrid,
    band_metrics,
    bands,
    card_errors,
    least_squares_card,
    refined_card,
    with_sweep,
    with_total_bands,
)
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.prony import PronySeries, read_identification

with pipeline_step(snakemake) as log:
    replicates, log10_t = [], None
    for path in snakemake.input.batches:
        with open(path) as handle:
            batch = json.load(handle)
        log10_t = batch["grid"]["log10_t"]
        replicates.extend(batch["replicates"])
    u = snakemake.params.uncertainty
    config = snakemake.params.identification
    grid = PredictionGrid.on_times(
        config, log10_t, data_temperatures_C=replicates[0]["temperature_C"]
    )
    replicates = [with_sweep(r, grid) for r in replicates]
    card = PronySeries.load_json(snakemake.input.prony)
    master = read_identification(
        snakemake.input.master_curve, snakemake.input.shift_fit, snakemake.input.fit
    )
    refined = refined_card(*master, config, u["refined_terms_factor"])
    errors = card_errors(
        card, refined=refined, least_squares=least_squares_card(*master, config), grid=grid
    )
    result = bands(replicates, levels=u["levels"])
    result = with_total_bands(result, errors["discretisation"], errors["model_form"])
    result.update(
        grid=grid.to_dict(),
        segment=replicates[0]["segment"],
        temperature_C=replicates[0]["temperature_C"],
        refined_terms=len(refined.tau),
    )
    log.info("bands from %d replicates; refined card %d terms", len(replicates), len(refined.tau))
    atomic_write_json(snakemake.output.bands, result)
    atomic_write_json(snakemake.output.metrics, band_metrics(result))
