"""Snakemake adapter: paper Fig. 6 (dual programming: recovery curves and their separation)."""

import json

import matplotlib.pyplot as plt
import pandas as pd

from smpvisco.core.provenance import pipeline_step
from smpvisco.reporting.recovery_plots import fig6_dual_programming

with pipeline_step(snakemake):
    cases = snakemake.params.cases
    model = {c: pd.read_csv(p) for c, p in zip(cases, snakemake.input.histories, strict=True)}
    virtual = None
    if len(snakemake.input.virtual_histories):
        virtual = {
            c: pd.read_csv(p) for c, p in zip(cases, snakemake.input.virtual_histories, strict=True)
        }
    bands = json.loads(open(snakemake.input.bands).read()) if snakemake.input.bands else None
    p = snakemake.params
    fig = fig6_dual_programming(
        model,
        virtual,
        p.pairs,
        separation_pair=p.separation_pair,
        merge_pair=p.merge_pair,
        threshold=p.threshold,
        measure=p.measure,
        recovery_segment=p.recovery_segment,
        paper_separation_C=p.paper_separation_C,
        paper_merge_C=p.paper_merge_C,
        bands=bands,
    )
    fig.savefig(snakemake.output.figure, dpi=130)
    plt.close(fig)
