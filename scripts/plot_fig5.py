"""Snakemake adapter: paper Fig. 5 (multi-stage free recovery: strain and temperature)."""

import json

import matplotlib.pyplot as plt
import pandas as pd

from smpvisco.core.provenance import pipeline_step
from smpvisco.reporting.recovery_plots import fig5_multi_stage

with pipeline_step(snakemake):
    (history,) = snakemake.input.history
    virtual = None
    if len(snakemake.input.virtual_history):
        (virtual_history,) = snakemake.input.virtual_history
        virtual = pd.read_csv(virtual_history)
    bands = json.loads(open(snakemake.input.bands).read()) if snakemake.input.bands else None
    (case,) = snakemake.params.cases
    fig = fig5_multi_stage(
        pd.read_csv(history),
        virtual,
        unload_segment=snakemake.params.unload_segment,
        bands=bands,
        case=case,
    )
    fig.savefig(snakemake.output.figure, dpi=130)
    plt.close(fig)
