"""Snakemake adapter: master curve + log-log polynomial -> Prony series (staircase eqs. 7-9,
or least squares) with both routes' RMS against N, and the FE exports."""

import pandas as pd

from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.card_choice import card_from_config
from smpvisco.identification.card_exports.write import context_from_run, write_cards
from smpvisco.identification.prony import read_identification

with pipeline_step(snakemake) as log:
    log10_t, log10_E, shift, poly = read_identification(
        snakemake.input.master_curve, snakemake.input.shift_fit, snakemake.input.fit
    )
    choice = card_from_config(
        log10_t,
        log10_E,
        shift,
        snakemake.params.T_ref,
        config={
            "prony": snakemake.params.prony,
            "spectrum": snakemake.params.spectrum,
            "prony_least_squares": snakemake.params.least_squares,
        },
        poly=poly,
        master_frequency=pd.read_csv(snakemake.input.master_frequency),
        source=snakemake.input.master_curve,
    )
    for record in choice.negative_moduli:
        log.warning("negative staircase modulus resolved: %s", record.to_dict())
    m = choice.metrics
    log.info("card route %s, RMS log10 E %.4g", m["route"], m["prony_rms_log10E"])
    choice.series.save_json(snakemake.output.prony)
    choice.series.to_csv(snakemake.output.table)
    context = context_from_run(
        snakemake.input.shift_factors,
        snakemake.input.shift_fit,
        dataset=snakemake.params.dataset,
        card_route=m["route"],
        paper=snakemake.params.paper,
    )
    write_cards(choice.series, context, snakemake.output)
    atomic_write_csv(snakemake.output.rms_vs_n, choice.rms_curve)
    atomic_write_json(snakemake.output.metrics, choice.metrics)
