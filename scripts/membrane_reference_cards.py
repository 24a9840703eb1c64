"""Snakemake adapter: the reference cards of the workflow's card (its route's refined card,
the discretisation reference, and for a staircase card the least-squares card, the model
form), the references of the membrane's total bands."""

from smpvisco.analysis.uncertainty.card_references import reference_cards_of_run
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step

with pipeline_step(snakemake) as log:
    references = reference_cards_of_run(
        snakemake.input, snakemake.params.identification, snakemake.params.refined_terms_factor
    )
    cards = references.as_dicts()
    for name, path in zip(snakemake.params.names, snakemake.output.cards, strict=True):
        atomic_write_json(path, cards[name])
    log.info(
        "reference cards %s; refined card %d terms",
        snakemake.params.names,
        len(cards["refined"]["tau"]),
    )
