"""Snakemake adapter: replicate strip runs -> bands of the recovery curves and temperatures."""

import json

from smpvisco.analysis.strip_bands import strip_band_metrics, strip_bands
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step

with pipeline_step(snakemake) as log:
    replicates = []
    for path in snakemake.input.batches:
        with open(path) as handle:
            replicates.extend(json.load(handle)["replicates"])
    bands = strip_bands(replicates, levels=snakemake.params.levels)
    log.info("strip bands from %d replicates", bands["n_replicates"])
    atomic_write_json(snakemake.output.bands, bands)
    atomic_write_json(snakemake.output.metrics, strip_band_metrics(bands))
