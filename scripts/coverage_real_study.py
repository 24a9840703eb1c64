"""Snakemake adapter: the ingested isotherms -> leave-one-isotherm-out coverage of the
prediction bands (and our shift factors' z-scores against independent ones, if given)."""

import pandas as pd

from smpvisco.analysis.uncertainty.coverage_real import factor_zscores, leave_one_isotherm_out
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.formats.shift_factors import read_shift_factors

with pipeline_step(snakemake) as log:
    study = leave_one_isotherm_out(
        pd.read_csv(snakemake.input.segments),
        snakemake.params.identification,
        snakemake.params.dataset_format,
    )
    summary = {key: value for key, value in study.items() if key != "folds"}
    if snakemake.input.independent:
        ours = pd.read_csv(snakemake.input.shift_factors)
        summary["shift_factor_zscores"] = factor_zscores(
            ours, read_shift_factors(snakemake.input.independent)
        )
    for pct, channels in study["coverage"].items():
        for name, entry in channels.items():
            log.info(
                "%s %% band, %s: %d of %d points inside (%.3f)",
                pct,
                name,
                entry["inside"],
                entry["points"],
                entry["coverage"],
            )
    log.info("%d folds in %.1f s CPU", study["n_isotherms"], study["cpu_seconds"])
    atomic_write_json(snakemake.output.coverage, summary)
    atomic_write_json(snakemake.output.folds, study["folds"])
