"""Snakemake adapter: the strip protocols on the Prony card of each replicate of a batch."""

import json

from smpvisco.analysis.uncertainty.strip_bands import strip_predictions
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.mechanics.protocols import protocols_from_config

with pipeline_step(snakemake) as log:
    with open(snakemake.input.replicates) as handle:
        replicates = json.load(handle)["replicates"]
    protocols = protocols_from_config(snakemake.params.protocols)
    out = []
    for replicate in replicates:
        prediction = strip_predictions(replicate["card"], protocols, snakemake.params.settings)
        prediction["replicate"] = replicate["replicate"]
        out.append(prediction)
        log.info("replicate %d: %d protocols", replicate["replicate"], len(protocols))
    atomic_write_json(snakemake.output.strips, {"replicates": out})
