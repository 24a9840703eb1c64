"""Snakemake adapter: protocol variants on the default mesh -> the onset sensitivity table."""

import json
from pathlib import Path

import pandas as pd

from smpvisco.analysis.studies.onset_sensitivity import default_run_onsets, onset_rows
from smpvisco.core.io import atomic_write_csv
from smpvisco.core.provenance import pipeline_step

with pipeline_step(snakemake) as log:
    names = snakemake.params.variants
    recoveries = {
        name: json.loads(Path(path).read_text())["recovery"]
        for name, path in zip(names, snakemake.input.metrics, strict=True)
    }
    default_holes = pd.read_csv(snakemake.input.holes[names.index("default")])
    # other onset definitions on the default run's curve, as rows of their own
    definitions = {
        row.pop("variant"): row
        for row in default_run_onsets(default_holes, snakemake.params.membrane)
    }
    rows = onset_rows({**recoveries, **definitions})
    table = pd.DataFrame(rows)
    log.info("onset sensitivity:\n%s", table.to_string(index=False))
    atomic_write_csv(snakemake.output.table, table)
