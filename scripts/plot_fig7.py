"""Snakemake adapter: paper Fig. 7 (periodic membrane and the unit-cell mesh)."""

import matplotlib.pyplot as plt

from smpvisco.core.provenance import pipeline_step
from smpvisco.fe.mesh import build_unit_cell, membrane_geometry
from smpvisco.reporting.membrane_plots import fig7_unit_cell

with pipeline_step(snakemake):
    section = snakemake.params.membrane
    cell = build_unit_cell(membrane_geometry(section))
    fig = fig7_unit_cell(cell, tiles=section["output"]["tile"])
    fig.savefig(snakemake.output.figure, dpi=130)
    plt.close(fig)
