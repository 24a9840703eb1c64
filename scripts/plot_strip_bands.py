"""Snakemake adapter: the strip recovery curves with their bootstrap bands."""

import json

import matplotlib.pyplot as plt

from smpvisco.core.provenance import pipeline_step
from smpvisco.reporting.uncertainty_plots import fig_strip_bands

with pipeline_step(snakemake):
    with open(snakemake.input.bands) as handle:
        bands = json.load(handle)
    fig = fig_strip_bands(bands, dataset_label=f"({snakemake.params.name})")
    fig.savefig(snakemake.output.figure, dpi=130)
    plt.close(fig)
