"""Snakemake adapter: replicate batches -> each card's sweep, noise and total bands, and
their metrics."""

import json

from smpvisco.analysis.uncertainty.card_references import reference_cards_of_run
from smpvisco.analysis.uncertainty.combined_bands import combined_bands
from smpvisco.analysis.uncertainty.percentile_bands import band_metrics
from smpvisco.analysis.uncertainty.replicate_predictions import PredictionGrid, with_sweep
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.prony import PronySeries

with pipeline_step(snakemake) as log:
    replicates, log10_t, notes, misfit = [], None, {}, None
    for path in snakemake.input.batches:
        with open(path) as handle:
            batch = json.load(handle)
        log10_t = batch["grid"]["log10_t"]
        notes = batch.get("replicate_model", {})
        misfit = batch.get("misfit")
        replicates.extend(batch["replicates"])
    u = snakemake.params.uncertainty
    config = snakemake.params.identification
    grid = PredictionGrid.on_times(
        config, log10_t, data_temperatures_C=replicates[0]["temperature_C"]
    )
    replicates = [with_sweep(r, grid) for r in replicates]
    card = PronySeries.load_json(snakemake.input.prony)
    references = reference_cards_of_run(snakemake.input, config, u["refined_terms_factor"])
    with open(snakemake.input.shift_fit) as handle:
        shift_fit = json.load(handle)
    result = combined_bands(
        replicates, u["levels"], references.errors(card, grid), card, shift_fit, grid
    )
    result.update(
        grid=grid.to_dict(),
        segment=replicates[0]["segment"],
        temperature_C=replicates[0]["temperature_C"],
        refined_terms=len(references.refined.tau),
    )
    # metadata only where the replicates or the references differ from the staircase on
    # raw segments (whose bands keep their bytes)
    if notes:
        result["replicate_model"] = notes
    if misfit:
        result["misfit"] = misfit
    if references.notes:
        result["references"] = references.notes
    log.info(
        "bands from %d replicates; refined card %d terms",
        len(replicates),
        len(references.refined.tau),
    )
    atomic_write_json(snakemake.output.bands, result)
    atomic_write_json(snakemake.output.metrics, band_metrics(result))
