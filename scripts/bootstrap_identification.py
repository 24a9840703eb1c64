"""Snakemake adapter: one batch of bootstrap replicates through the identification chain
(no sweep: the ``uncertainty_bands`` step predicts it from each replicate's card)."""

import json

import pandas as pd

from smpvisco.analysis.uncertainty.replicate_noise import ReplicateModel
from smpvisco.analysis.uncertainty.replicate_predictions import reduced_times
from smpvisco.analysis.uncertainty.replicate_runs import run_replicates
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step

with pipeline_step(snakemake) as log:
    u = snakemake.params.uncertainty
    config = snakemake.params.identification
    segments = pd.read_csv(snakemake.input.segments)
    with open(snakemake.input.report) as handle:
        report = json.load(handle)
    master = pd.read_csv(snakemake.input.master_curve)["log10_t_reduced"]
    log10_t = reduced_times((master.min(), master.max()))
    batch = int(snakemake.wildcards.batch)
    first = batch * u["replicates_per_job"]
    indices = range(first, min(first + u["replicates_per_job"], u["replicates"]))
    data = {
        "dataset_format": snakemake.params.dataset_format,
        "shift_factors": snakemake.input.shift_factors or None,
    }
    replicates = run_replicates(segments, report, config, log10_t, indices, seed=u["seed"], **data)
    log.info("replicates %d..%d identified", indices.start, indices.stop - 1)
    content = {"grid": {"log10_t": log10_t.tolist()}, "replicates": replicates}
    model = ReplicateModel.of(segments, report, **data).with_misfit(config)
    notes = model.notes()
    if notes:  # none for raw segments
        content["replicate_model"] = notes
    if model.misfit is not None:  # the chain's chi^2 exceeds 1
        content["misfit"] = model.misfit.notes()
    atomic_write_json(snakemake.output.replicates, content)
