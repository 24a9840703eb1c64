"""Snakemake adapter: identification artifacts against the virtual specimen's truth."""

import json

import pandas as pd

from smpvisco.analysis.checks import evaluation
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.synthetic import truth_file

with pipeline_step(snakemake) as log:
    spec = truth_file.load_truth(snakemake.input.truth)
    series = PronySeries.load_json(snakemake.input.prony)
    shift_fit = json.loads(open(snakemake.input.shift_fit).read())
    master = pd.read_csv(snakemake.input.master_curve)
    sweep = pd.read_csv(snakemake.input.sweep)
    frequency = snakemake.params.dma["frequency_hz"]
    span = (master["log10_t_reduced"].min(), master["log10_t_reduced"].max())
    result = {
        "truth_file": snakemake.input.truth,
        "shift": evaluation.shift_vs_truth(
            spec,
            pd.read_csv(snakemake.input.shift_factors),
            ShiftFunction.from_dict(shift_fit[shift_fit["selected"]]),
            series.T_ref,
        ),
        "modulus": evaluation.modulus_vs_truth(spec, series, span),
        "spectrum": evaluation.spectrum_vs_truth(
            spec, pd.read_csv(snakemake.input.spectrum), series.T_ref
        ),
        "sweep": evaluation.sweep_vs_truth(spec, sweep, frequency),
        "sweep_cell_averaged": evaluation.sweep_vs_truth(
            spec, sweep, frequency, column_suffix="_cell_averaged"
        ),
    }
    log.info("shift vs truth: %s", result["shift"])
    atomic_write_json(snakemake.output.metrics, result)
