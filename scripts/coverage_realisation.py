"""Snakemake adapter: one noise realisation of the virtual specimen, its bands vs the truth."""

from smpvisco.analysis.coverage import realisation
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step

with pipeline_step(snakemake) as log:
    c = snakemake.params.coverage
    k = int(snakemake.wildcards.realisation)
    result = realisation(
        snakemake.input.truth,
        snakemake.params.identification,
        c["seed"] + k,
        replicates=c["replicates"],
        bootstrap_seed=c["bootstrap_seed"],
        refined_terms_factor=snakemake.params.refined_terms_factor,
    )
    log.info("realisation %d (noise seed %d) judged", k, result["seed"])
    atomic_write_json(snakemake.output.realisation, result)
