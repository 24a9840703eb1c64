"""Snakemake adapter: replicate strip runs -> noise and total bands of the recovery curves
and temperatures (total: widened by the card's differences from the refined and the
least-squares card, run through the same protocols)."""

import json

from smpvisco.analysis.bootstrap import least_squares_card, refined_card
from smpvisco.analysis.strip_bands import (
    strip_band_metrics,
    strip_bands,
    strip_predictions,
    with_total_strip_bands,
)
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.prony import read_identification
from smpvisco.mechanics.protocols import protocols_from_config

with pipeline_step(snakemake) as log:
    replicates = []
    for path in snakemake.input.batches:
        with open(path) as handle:
            replicates.extend(json.load(handle)["replicates"])
    bands = strip_bands(replicates, levels=snakemake.params.levels)
    config, settings = snakemake.params.identification, snakemake.params.settings
    protocols = protocols_from_config(snakemake.params.protocols)
    master = read_identification(
        snakemake.input.master_curve, snakemake.input.shift_fit, snakemake.input.fit
    )
    with open(snakemake.input.prony) as handle:
        card = json.load(handle)
    others = {
        "refined": refined_card(*master, config, snakemake.params.refined_terms_factor),
        "least_squares": least_squares_card(*master, config),
    }
    runs = {name: strip_predictions(c.to_dict(), protocols, settings) for name, c in others.items()}
    bands = with_total_strip_bands(bands, strip_predictions(card, protocols, settings), **runs)
    log.info("strip bands from %d replicates, with total bands", bands["n_replicates"])
    atomic_write_json(snakemake.output.bands, bands)
    atomic_write_json(snakemake.output.metrics, strip_band_metrics(bands))
