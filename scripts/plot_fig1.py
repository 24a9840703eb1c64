"""Snakemake adapter: paper Fig. 1 (master curve with the discrete model; spectrum G_i)."""

import json

import matplotlib.pyplot as plt
import pandas as pd

from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.prony import PronySeries
from smpvisco.reporting.plotting import fig1_master_curve

with pipeline_step(snakemake):
    master = pd.read_csv(snakemake.input.master_curve)
    series = PronySeries.load_json(snakemake.input.prony)
    # A dataset name is text, never mathtext: "$" would start a formula in matplotlib.
    name = str(snakemake.params.dataset).replace("$", r"\$")
    bands = json.loads(open(snakemake.input.bands).read()) if snakemake.input.bands else None
    fig = fig1_master_curve(master, series, dataset_label=f"({name})", bands=bands)
    fig.savefig(snakemake.output.figure, dpi=130)
    plt.close(fig)
