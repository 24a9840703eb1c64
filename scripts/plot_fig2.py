"""Snakemake adapter: paper Fig. 2 (shift factors, polynomial and WLF fits, eq. 10)."""

import json

import matplotlib.pyplot as plt
import pandas as pd

from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.reporting.plotting import fig2_shift_factors

with pipeline_step(snakemake):
    factors = pd.read_csv(snakemake.input.shift_factors)
    shift_fit = json.loads(open(snakemake.input.shift_fit).read())
    # polynomial and WLF as in the paper's Fig. 2; Arrhenius when the data chose it
    shown = ("polynomial", "wlf", "arrhenius" if shift_fit["selected"] == "arrhenius" else None)
    fits = {
        name: ShiftFunction.from_dict(shift_fit[name])
        for name in shown
        if name and shift_fit.get(name)
    }
    bands = json.loads(open(snakemake.input.bands).read()) if snakemake.input.bands else None
    selected = shift_fit["selected"]
    paper = snakemake.params.paper_shift
    fig = fig2_shift_factors(
        factors,
        fits,
        ShiftFunction.polynomial(paper) if paper else None,
        T_ref=snakemake.params.T_ref,
        bands=bands,
        selected=(selected, ShiftFunction.from_dict(shift_fit[selected])),
    )
    fig.savefig(snakemake.output.figure, dpi=130)
    plt.close(fig)
