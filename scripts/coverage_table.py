"""Snakemake adapter: coverage realisations -> the coverage table and the dispersion check."""

import json

import pandas as pd

from smpvisco.analysis.uncertainty.coverage_tables import (
    coverage_metrics,
    coverage_table,
    dispersion_table,
)
from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.provenance import pipeline_step

with pipeline_step(snakemake) as log:
    realisations = []
    for path in snakemake.input.realisations:
        with open(path) as handle:
            realisations.append(json.load(handle))
    rows = coverage_table(realisations)
    dispersion = dispersion_table(realisations)
    log.info("coverage:\n%s", pd.DataFrame(rows).to_string(index=False))
    log.info("dispersion:\n%s", pd.DataFrame(dispersion).to_string(index=False))
    atomic_write_csv(snakemake.output.table, pd.DataFrame(rows))
    atomic_write_csv(snakemake.output.dispersion, pd.DataFrame(dispersion))
    atomic_write_json(snakemake.output.metrics, coverage_metrics(rows))
