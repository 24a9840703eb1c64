"""Snakemake adapter: paper Fig. 7 (periodic membrane and the unit-cell mesh)."""

import matplotlib.pyplot as plt

from smpvisco.core.provenance import pipeline_step
from smpvisco.fe.mesh import build_unit_cell, geometry_from_config
from smpvisco.reporting.membrane_plots import fig7_unit_cell

with pipeline_step(snakemake):
    section = snakemake.params.membrane
    geometry = geometry_from_config(
        {"geometry": section["geometry"], "mesh": section[section["mesh_key"]]}, "config.yaml"
    )
    fig = fig7_unit_cell(build_unit_cell(geometry), tiles=section["output"]["tile"])
    fig.savefig(snakemake.output.figure, dpi=130)
    plt.close(fig)
