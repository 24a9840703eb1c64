"""Snakemake adapter: the N study (smpvisco.analysis.studies.n_study) against the virtual
experiment, or against the finest N when no truth is configured."""

import json

import pandas as pd

from smpvisco.analysis.claims.recovery_claims import n_study_summary
from smpvisco.analysis.studies.n_study import StaircaseInputs, StudyRuns, n_study
from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.labels import VIRTUAL_LABEL
from smpvisco.core.provenance import add_timings, pipeline_step
from smpvisco.identification.staircase import read_identification
from smpvisco.mechanics.protocols import protocols_from_config
from smpvisco.mechanics.uniaxial import StepControl

with pipeline_step(snakemake) as log:
    params = snakemake.params
    log10_t, log10_E, shift, poly = read_identification(
        snakemake.input.master_curve, snakemake.input.shift_fit, snakemake.input.fit
    )
    with open(snakemake.input.shift_fit) as handle:
        T_ref = json.load(handle)["T_ref"]  # the reference the master curve was shifted to
    identification = StaircaseInputs(
        log10_t=log10_t,
        log10_E=log10_E,
        shift=shift,
        poly=poly,
        T_ref=T_ref,
        prony=params.prony,
        spectrum=params.spectrum,
        source=snakemake.input.master_curve,
    )
    runs = StudyRuns(
        protocols=protocols_from_config(params.protocols),
        cases=list(params.cases),
        control=StepControl.from_dict(params.step_control),
        metrics=params.metrics,
    )
    references = {
        case: pd.read_csv(path)
        for case, path in zip(params.cases, snakemake.input.reference, strict=True)
    }
    table, label = n_study(
        identification,
        runs,
        params.n_terms,
        references=references,
        reference_label=VIRTUAL_LABEL,
        log=log,
    )
    log.info("N study against %s:\n%s", label, table.to_string())
    # Wall times vary from run to run: they go to the timing log, not to n_study.csv.
    add_timings(
        run_s=dict(
            zip(
                table["case"] + "_N" + table["n_terms_requested"].astype(str),
                table.pop("wall_time_s"),
                strict=True,
            )
        )
    )
    atomic_write_csv(snakemake.output.table, table)
    atomic_write_json(snakemake.output.metrics, n_study_summary(table, label))
