"""Snakemake adapter: master curve + log-log polynomial -> Prony series (staircase eqs. 7-9,
or least squares) with both routes' RMS against N, and the FE exports."""

from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.card_exports.write import context_from_run, write_cards
from smpvisco.identification.steps.card import card as card_step
from smpvisco.identification.steps.results import ShiftedData, read_polynomial

with pipeline_step(snakemake) as log:
    shifted = ShiftedData.read(snakemake.input)
    poly = read_polynomial(snakemake.input.fit)
    choice = card_step(
        shifted,
        poly,
        {
            "prony": snakemake.params.prony,
            "spectrum": snakemake.params.spectrum,
            "prony_least_squares": snakemake.params.least_squares,
        },
        source=snakemake.input.master_curve,
    )
    for record in choice.negative_moduli:
        log.warning("negative staircase modulus resolved: %s", record.to_dict())
    m = choice.metrics
    log.info("card route %s, RMS log10 E %.4g", m["route"], m["prony_rms_log10E"])
    choice.write(snakemake.output)
    context = context_from_run(
        snakemake.input.shift_factors,
        snakemake.input.shift_fit,
        dataset=snakemake.params.dataset,
        card_route=m["route"],
        paper=snakemake.params.paper,
    )
    write_cards(choice.series, context, snakemake.output)
