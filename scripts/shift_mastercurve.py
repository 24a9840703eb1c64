"""Snakemake adapter: segments -> shift factors, shift-function fits, master curve."""

import pandas as pd

from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.tts import shift_segments

with pipeline_step(snakemake) as log:
    segments = pd.read_csv(snakemake.input.segments)
    result = shift_segments(
        segments, source=snakemake.input.segments, **snakemake.params.mastercurve
    )
    log.info("selected shift function: %s", result.selected)
    atomic_write_csv(snakemake.output.shift_factors, result.factors)
    atomic_write_json(snakemake.output.shift_fit, result.shift_fit_dict())
    atomic_write_csv(snakemake.output.master_curve, result.master_curve)
    atomic_write_json(snakemake.output.metrics, result.metrics())
