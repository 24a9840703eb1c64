"""Snakemake adapter: segments (or frequency sweeps, or a given master curve) -> shift
factors, shift-function fits, master curve."""

import pandas as pd

from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.by_format import shift_by_format

with pipeline_step(snakemake) as log:
    segments = pd.read_csv(snakemake.input.segments)
    result = shift_by_format(
        segments,
        snakemake.params.dataset_format,
        snakemake.params.mastercurve,
        shift_factors=snakemake.input.shift_factors or None,
        source=snakemake.input.segments,
    )
    log.info("selected shift function: %s", result["shift_fit"]["selected"])
    atomic_write_csv(snakemake.output.shift_factors, result["factors"])
    atomic_write_json(snakemake.output.shift_fit, result["shift_fit"])
    atomic_write_csv(snakemake.output.master_curve, result["master_curve"])
    frequency = result["master_frequency"]
    if frequency is None:
        frequency = pd.DataFrame(columns=["segment", "temperature_C", "log10_omega_reduced"])
    atomic_write_csv(snakemake.output.master_frequency, frequency)
    atomic_write_json(snakemake.output.metrics, result["metrics"])
