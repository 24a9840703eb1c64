"""Snakemake adapter: the temperature-memory map at one heating rate, with noise and total
bands (total: widened by the maps of the reference cards of the card's route)."""

import json

import numpy as np
import pandas as pd

from smpvisco.analysis.uncertainty.card_references import reference_cards_of_run
from smpvisco.analysis.uncertainty.strip_bands import map_protocols, map_table, map_with_bands
from smpvisco.core.io import atomic_write_csv
from smpvisco.core.provenance import pipeline_step

with pipeline_step(snakemake) as log:
    m = snakemake.params.map
    grid = m["programming_C"]
    programming = np.arange(grid["start"], grid["stop"] + 0.5 * grid["step"], grid["step"])
    protocols = map_protocols(
        snakemake.params.family,
        family=snakemake.params.family_name,
        programming=programming,
        heating_rates=[float(snakemake.wildcards.rate)],
        parameter=snakemake.params.parameter,
        rate_segment=m["rate_segment"],
    )
    settings, parameter = snakemake.params.settings, snakemake.params.parameter
    with open(snakemake.input.prony) as handle:
        point = map_table(json.load(handle), protocols, settings, parameter)
    replicates = []
    for path in snakemake.input.replicates:
        with open(path) as handle:
            replicates.extend(json.load(handle)["replicates"])
    replicate_tables = [
        map_table(r["card"], protocols, settings, parameter) for r in replicates[: m["replicates"]]
    ]
    references = reference_cards_of_run(
        snakemake.input, snakemake.params.identification, snakemake.params.refined_terms_factor
    )
    other_tables = {
        name: None if card is None else map_table(card, protocols, settings, parameter)
        for name, card in references.as_dicts().items()
    }
    table = map_with_bands(point, replicate_tables, levels=m["levels"], **other_tables)
    log.info("map at %s degC/min:\n%s", snakemake.wildcards.rate, pd.DataFrame(table))
    atomic_write_csv(snakemake.output.table, pd.DataFrame(table))
