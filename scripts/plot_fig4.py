"""Snakemake adapter: paper Fig. 4 (temperature memory: recovery curves, branch stresses)."""

import json

import matplotlib.pyplot as plt
import pandas as pd

from smpvisco.core.provenance import pipeline_step
from smpvisco.reporting.recovery_plots import fig4_temperature_memory


def load(cases, histories, snapshots, segment):
    frames = {c: pd.read_csv(p) for c, p in zip(cases, histories, strict=True)}
    snaps = {c: json.loads(open(p).read()) for c, p in zip(cases, snapshots, strict=True)}
    distributions = {
        c: (s["segments"][segment]["tau_s"], s["segments"][segment]["branch_axial_stress_MPa"])
        for c, s in snaps.items()
    }
    material = next(iter(snaps.values()))["material"]
    return frames, distributions, (material["tau_s"], material["G_MPa"])


with pipeline_step(snakemake):
    cases, segment = snakemake.params.cases, snakemake.params.snapshot_segment
    model, distributions, spectrum = load(
        cases, snakemake.input.histories, snakemake.input.snapshots, segment
    )
    virtual = virtual_distributions = virtual_spectrum = None
    if len(snakemake.input.virtual_histories):
        virtual, virtual_distributions, virtual_spectrum = load(
            cases, snakemake.input.virtual_histories, snakemake.input.virtual_snapshots, segment
        )
    bands = json.loads(open(snakemake.input.bands).read()) if snakemake.input.bands else None
    fig = fig4_temperature_memory(
        model,
        virtual,
        snakemake.params.programming,
        distributions,
        virtual_distributions,
        spectrum,
        virtual_spectrum=virtual_spectrum,
        recovery_segment=snakemake.params.recovery_segment,
        snapshot_label=f"end of segment '{segment}'",
        bands=bands,
    )
    fig.savefig(snakemake.output.figure, dpi=130)
    plt.close(fig)
