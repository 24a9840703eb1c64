"""Snakemake adapter: paper Fig. 3 (E' and tan d: prediction against the measured sweep)."""

import json

import matplotlib.pyplot as plt
import pandas as pd

from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.formats.temperature_sweep import read_temperature_sweep
from smpvisco.reporting.plotting import fig3_dma_sweep

with pipeline_step(snakemake):
    predicted = pd.read_csv(snakemake.input.sweep)
    measured = (
        read_temperature_sweep(snakemake.input.measured) if snakemake.input.measured else None
    )
    bands = json.loads(open(snakemake.input.bands).read()) if snakemake.input.bands else None
    fig = fig3_dma_sweep(
        predicted,
        measured,
        frequency_hz=snakemake.params.dma["frequency_hz"],
        measured_label=f"({snakemake.params.dataset})",
        bands=bands,
    )
    fig.savefig(snakemake.output.figure, dpi=130)
    plt.close(fig)
