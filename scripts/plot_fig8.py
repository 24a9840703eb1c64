"""Snakemake adapter: paper Fig. 8 (pattern after each programming step and on recovery)."""

import json
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from smpvisco.core.provenance import pipeline_step
from smpvisco.fe.driver import aspect_heating_curve
from smpvisco.fe.mesh import build_unit_cell, geometry_from_config
from smpvisco.reporting.membrane_plots import (
    fig8_pattern_transformation,
    read_snapshots,
    select_fig8_snapshots,
)

with pipeline_step(snakemake):
    section = snakemake.params.membrane
    geometry = geometry_from_config(
        {"geometry": section["geometry"], "mesh": section[section["mesh_key"]]}, "config.yaml"
    )
    segments = section["protocol"]["segments"]
    recovery = section["recovery_segment"]
    programming = [s["name"] for s in segments if s["kind"] == "strain_ramp"] + ["release"]
    temperatures = [40.0, *section["output"]["recovery_snapshots_C"], 170.0]
    snapshots = select_fig8_snapshots(
        read_snapshots(snakemake.input.series, snakemake.input.snapshots),
        programming,
        recovery,
        temperatures,
    )
    metrics = json.loads(Path(snakemake.input.metrics).read_text())
    fig = fig8_pattern_transformation(
        build_unit_cell(geometry),
        snapshots,
        recovery_curve=aspect_heating_curve(pd.read_csv(snakemake.input.holes), recovery),
        metrics=metrics["recovery"],
        paper_sequence=snakemake.params.paper_sequence,
        tiles=section["output"]["tile"],
    )
    fig.savefig(snakemake.output.figure, dpi=120)
    plt.close(fig)
