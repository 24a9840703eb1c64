"""Snakemake adapter: one noise realisation of the virtual specimen, its bands vs the truth."""

from smpvisco.analysis.coverage import realisation, realisation_seeds
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.mechanics.protocols import protocols_from_config

with pipeline_step(snakemake) as log:
    c = snakemake.params.coverage
    strips = snakemake.params.strips
    if strips:
        strips = {**strips, "protocols": protocols_from_config(strips["family"])}
    noise_seed, bootstrap_seed = realisation_seeds(c, int(snakemake.wildcards.realisation))
    result = realisation(
        snakemake.input.truth,
        snakemake.params.identification,
        noise_seed,
        replicates=c["replicates"],
        bootstrap_seed=bootstrap_seed,
        refined_terms_factor=snakemake.params.refined_terms_factor,
        strips=strips,
    )
    log.info("noise seed %d, bootstrap seed %d: judged", noise_seed, bootstrap_seed)
    atomic_write_json(snakemake.output.realisation, result)
