"""Snakemake adapter: one noise realisation of the virtual specimen, its bands vs the truth."""

from smpvisco.analysis.uncertainty.coverage_realisations import (
    realisation,
    realisation_seeds,
    realisation_truth,
)
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.mechanics.protocols import protocols_from_config

with pipeline_step(snakemake) as log:
    c = snakemake.params.coverage
    strips = snakemake.params.strips
    if strips:
        strips = {**strips, "protocols": protocols_from_config(strips["family"])}
    k = int(snakemake.wildcards.realisation)
    noise_seed, bootstrap_seed = realisation_seeds(c, k)
    result = realisation(
        realisation_truth(snakemake.input.truth, c, k),
        snakemake.params.identification,
        noise_seed,
        replicates=c["replicates"],
        bootstrap_seed=bootstrap_seed,
        refined_terms_factor=snakemake.params.refined_terms_factor,
        strips=strips,
        truths=c["truths"],
    )
    log.info(
        "truths %s, noise seed %d, bootstrap seed %d: judged",
        result["truths"],
        noise_seed,
        bootstrap_seed,
    )
    atomic_write_json(snakemake.output.realisation, result)
