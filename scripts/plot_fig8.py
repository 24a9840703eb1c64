"""Snakemake adapter: paper Fig. 8 (pattern after each programming step and on recovery)."""

import json
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from smpvisco.core.provenance import pipeline_step
from smpvisco.fe.holes import aspect_heating_curve
from smpvisco.fe.mesh import build_unit_cell, membrane_geometry
from smpvisco.mechanics.protocols import build_protocol
from smpvisco.reporting.membrane_plots import (
    fig8_marks,
    fig8_pattern_transformation,
    read_snapshots,
    select_fig8_snapshots,
)

with pipeline_step(snakemake):
    section = snakemake.params.membrane
    recovery = section["recovery_segment"]
    protocol = build_protocol("membrane", section["protocol"], "config.yaml:membrane.protocol")
    programming, temperatures = fig8_marks(
        protocol, recovery, section["output"]["recovery_snapshots_C"]
    )
    snapshots = select_fig8_snapshots(
        read_snapshots(snakemake.input.series, snakemake.input.snapshots),
        programming,
        recovery,
        temperatures,
    )
    metrics = json.loads(Path(snakemake.input.metrics).read_text())
    fig = fig8_pattern_transformation(
        build_unit_cell(membrane_geometry(section)),
        snapshots,
        recovery_curve=aspect_heating_curve(pd.read_csv(snakemake.input.holes), recovery),
        metrics=metrics["recovery"],
        paper_sequence=snakemake.params.paper_sequence,
        tiles=section["output"]["tile"],
    )
    fig.savefig(snakemake.output.figure, dpi=120)
    plt.close(fig)
