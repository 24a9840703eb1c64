"""Snakemake adapter: the refined (discretisation) and the least-squares (model form) card
of the workflow's master curve, the references of the membrane's total bands."""

from smpvisco.analysis.bootstrap import least_squares_card, refined_card
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.prony import read_identification

with pipeline_step(snakemake) as log:
    config = snakemake.params.identification
    master = read_identification(
        snakemake.input.master_curve, snakemake.input.shift_fit, snakemake.input.fit
    )
    refined = refined_card(*master, config, snakemake.params.refined_terms_factor)
    atomic_write_json(snakemake.output.refined, refined.to_dict())
    atomic_write_json(snakemake.output.least_squares, least_squares_card(*master, config).to_dict())
    log.info("refined card: %d terms", len(refined.tau))
