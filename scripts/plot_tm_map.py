"""Snakemake adapter: the temperature-memory map (one table per heating rate) as a figure."""

import matplotlib.pyplot as plt
import pandas as pd

from smpvisco.core.io import atomic_write_csv
from smpvisco.core.provenance import pipeline_step
from smpvisco.reporting.uncertainty_plots import fig_tm_map

with pipeline_step(snakemake):
    tables = [pd.read_csv(path) for path in snakemake.input.tables]
    atomic_write_csv(snakemake.output.table, pd.concat(tables, ignore_index=True))
    fig = fig_tm_map(tables)
    fig.savefig(snakemake.output.figure, dpi=130)
    plt.close(fig)
