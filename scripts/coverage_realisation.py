"""Snakemake adapter: one noise realisation of the virtual specimen, its bands vs the truth."""

from smpvisco.analysis.coverage import realisation
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.mechanics.protocols import protocols_from_config

with pipeline_step(snakemake) as log:
    c = snakemake.params.coverage
    strips = snakemake.params.strips
    if strips:
        strips = {**strips, "protocols": protocols_from_config(strips["family"])}
    k = int(snakemake.wildcards.realisation)
    result = realisation(
        snakemake.input.truth,
        snakemake.params.identification,
        c["seed"] + k,
        replicates=c["replicates"],
        bootstrap_seed=c["bootstrap_seed"],
        refined_terms_factor=snakemake.params.refined_terms_factor,
        strips=strips,
    )
    log.info("realisation %d (noise seed %d) judged", k, result["seed"])
    atomic_write_json(snakemake.output.realisation, result)
