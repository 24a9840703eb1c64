"""Snakemake adapter: the study runs per mesh -> convergence table, summary and figure."""

import json
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from smpvisco.analysis.studies.mesh_convergence import (
    convergence_summary,
    convergence_table,
    matching_mesh,
    run_from_artifacts,
)
from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.reporting.membrane_plots import mesh_convergence_figure

with pipeline_step(snakemake) as log:
    section = snakemake.params.membrane
    study = section["convergence"]
    runs = [
        run_from_artifacts(
            name,
            study["meshes"][name],
            json.loads(Path(metrics).read_text()),
            pd.read_csv(steps),
            section["recovery_segment"],
        )
        for name, metrics, steps in zip(
            snakemake.params.names, snakemake.input.metrics, snakemake.input.steps, strict=True
        )
    ]
    rows = convergence_table(runs, study["tolerance_C"])
    summary = convergence_summary(
        runs,
        tolerance_C=study["tolerance_C"],
        default_mesh=matching_mesh(study["meshes"], section[section["mesh_key"]]),
    )
    log.info("mesh convergence:\n%s", pd.DataFrame(rows).to_string(index=False))
    atomic_write_csv(snakemake.output.table, pd.DataFrame(rows))
    atomic_write_json(snakemake.output.summary, {**summary, "table": rows})
    fig = mesh_convergence_figure(rows, summary, snakemake.params.paper_sequence)
    fig.savefig(snakemake.output.figure, dpi=120)
    plt.close(fig)
