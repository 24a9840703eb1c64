"""Snakemake adapter: replicate strip runs -> noise and total bands of the recovery curves
and temperatures (total: widened by the card's differences from the reference cards of its
route, run through the same protocols)."""

import json

from smpvisco.analysis.uncertainty.card_references import reference_cards_of_run
from smpvisco.analysis.uncertainty.strip_bands import (
    strip_band_metrics,
    strip_bands,
    strip_predictions,
    with_total_strip_bands,
)
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.mechanics.protocols import protocols_from_config

with pipeline_step(snakemake) as log:
    replicates = []
    for path in snakemake.input.batches:
        with open(path) as handle:
            replicates.extend(json.load(handle)["replicates"])
    bands = strip_bands(replicates, levels=snakemake.params.levels)
    settings = snakemake.params.settings
    protocols = protocols_from_config(snakemake.params.protocols)
    with open(snakemake.input.prony) as handle:
        card = json.load(handle)
    references = reference_cards_of_run(
        snakemake.input, snakemake.params.identification, snakemake.params.refined_terms_factor
    )
    runs = {
        name: None if c is None else strip_predictions(c, protocols, settings)
        for name, c in references.as_dicts().items()
    }
    bands = with_total_strip_bands(bands, strip_predictions(card, protocols, settings), **runs)
    # as in bands.json: said only where the references are not the staircase's two
    if references.notes:
        bands["references"] = references.notes
    log.info("strip bands from %d replicates, with total bands", bands["n_replicates"])
    atomic_write_json(snakemake.output.bands, bands)
    atomic_write_json(snakemake.output.metrics, strip_band_metrics(bands))
