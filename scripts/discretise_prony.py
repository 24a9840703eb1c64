"""Snakemake adapter: master curve + log-log polynomial -> Prony series (eqs. 7-9) and exports."""

from smpvisco.core.io import atomic_write_json, atomic_write_text
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.prony import (
    abaqus_block,
    ansys_block,
    prony_from_config,
    read_identification,
)

with pipeline_step(snakemake) as log:
    log10_t, log10_E, shift, poly = read_identification(
        snakemake.input.master_curve, snakemake.input.shift_fit, snakemake.input.fit
    )
    fit = prony_from_config(
        log10_t,
        log10_E,
        shift,
        snakemake.params.T_ref,
        snakemake.params.prony,
        snakemake.params.spectrum,
        poly=poly,
        source=snakemake.input.master_curve,
    )
    for record in fit.negative_moduli:
        log.warning("negative staircase modulus resolved: %s", record.to_dict())
    fit.series.save_json(snakemake.output.prony)
    fit.series.to_csv(snakemake.output.table)
    atomic_write_text(snakemake.output.abaqus, abaqus_block(fit.series))
    atomic_write_text(snakemake.output.ansys, ansys_block(fit.series))
    atomic_write_json(snakemake.output.metrics, fit.metrics(log10_t, log10_E))
