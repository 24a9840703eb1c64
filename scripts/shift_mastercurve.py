"""Snakemake adapter: segments (or frequency sweeps, or a given master curve) -> shift
factors, shift-function fits, master curve."""

import pandas as pd

from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.steps.shift import shift as shift_step

with pipeline_step(snakemake) as log:
    shifted = shift_step(
        pd.read_csv(snakemake.input.segments),
        snakemake.params.dataset_format,
        snakemake.params.mastercurve,
        shift_factors=snakemake.input.shift_factors or None,
        source=snakemake.input.segments,
    )
    log.info("selected shift function: %s", shifted.shift_fit["selected"])
    model_form = shifted.shift_fit["model_form"]
    log.info(
        "shift law model-form sigma %.3g decades (leave-one-out), chain misfit factor %.3g",
        model_form["selected_model_form_sigma"],
        model_form["birge_factor"],
    )
    shifted.write(snakemake.output)
