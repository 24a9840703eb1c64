"""Snakemake adapter: replicate batches -> noise and total bands, and their metrics."""

import json

from smpvisco.analysis.bootstrap import (
    PredictionGrid,
    band_metrics,
    bands,
    discretisation_error,
    refined_card,
    scalar_discretisation_error,
    with_total_bands,
)
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.prony import PronySeries, read_identification

with pipeline_step(snakemake) as log:
    replicates, grid = [], None
    for path in snakemake.input.batches:
        with open(path) as handle:
            batch = json.load(handle)
        grid = batch["grid"]
        replicates.extend(batch["replicates"])
    u = snakemake.params.uncertainty
    card = PronySeries.load_json(snakemake.input.prony)
    log10_t, log10_E, shift, poly = read_identification(
        snakemake.input.master_curve, snakemake.input.shift_fit, snakemake.input.fit
    )
    refined = refined_card(
        log10_t, log10_E, shift, poly, snakemake.params.identification, u["refined_terms_factor"]
    )
    prediction_grid = PredictionGrid.from_dict(grid)
    error = discretisation_error(card, refined, prediction_grid)
    error.update(
        {
            f"scalar:{name}": value
            for name, value in scalar_discretisation_error(card, refined, prediction_grid).items()
        }
    )
    result = with_total_bands(bands(replicates, levels=u["levels"]), error)
    result.update(
        grid=grid,
        segment=replicates[0]["segment"],
        temperature_C=replicates[0]["temperature_C"],
        refined_terms=len(refined.tau),
    )
    log.info("bands from %d replicates; refined card %d terms", len(replicates), len(refined.tau))
    atomic_write_json(snakemake.output.bands, result)
    atomic_write_json(snakemake.output.metrics, band_metrics(result))
