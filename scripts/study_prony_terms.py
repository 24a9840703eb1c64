"""Snakemake adapter: the identification repeated with N Prony terms, each run through the
temperature-memory protocols and compared with the virtual experiment (or the finest N)."""

import pandas as pd

from smpvisco.analysis.recovery import recovery_metrics
from smpvisco.analysis.recovery_claims import n_study_summary, run_comparison
from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.labels import VIRTUAL_LABEL
from smpvisco.core.provenance import add_timings, pipeline_step
from smpvisco.identification.prony import fit_error, prony_from_config, read_identification
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import protocols_from_config
from smpvisco.mechanics.uniaxial import StepControl, run_protocol

with pipeline_step(snakemake) as log:
    log10_t, log10_E, shift, poly = read_identification(
        snakemake.input.master_curve, snakemake.input.shift_fit, snakemake.input.fit
    )
    spectrum, prony = snakemake.params.spectrum, snakemake.params.prony
    cases = snakemake.params.cases
    protocols = protocols_from_config(snakemake.params.protocols)
    control = StepControl.from_dict(snakemake.params.step_control)
    m = snakemake.params.metrics
    settings = dict(
        unload_segment=m["unload_segment"], levels=m["levels"], smoothing_C=m["rate_smoothing_C"]
    )
    n_terms = sorted(snakemake.params.n_terms)

    runs = {}
    for n in n_terms:
        fit = prony_from_config(
            log10_t,
            log10_E,
            shift,
            snakemake.params.T_ref,
            {**prony, "n_terms": n},
            spectrum,
            poly=poly,
            source=snakemake.input.master_curve,
        )
        material = ViscoelasticMaterial.from_prony(fit.series.to_dict())
        error = fit_error(fit.series, log10_t, log10_E)
        for case in cases:
            result = run_protocol(material, fit.series.shift, protocols[case], control)
            metrics = recovery_metrics(result.frame, **settings)
            runs[n, case] = (result, metrics, material.n_branches, error)
            log.info("N = %d, %s: %d steps, %.2f s", n, case, result.n_steps, result.wall_time_s)

    if len(snakemake.input.reference):
        reference_label = VIRTUAL_LABEL
        references = {}
        for case, path in zip(cases, snakemake.input.reference, strict=True):
            frame = pd.read_csv(path)
            references[case] = (frame, recovery_metrics(frame, **settings))
    else:
        reference_label = f"finest N = {n_terms[-1]} (no truth configured)"
        references = {c: (runs[n_terms[-1], c][0].frame, runs[n_terms[-1], c][1]) for c in cases}

    rows = []
    for (n, case), (result, metrics, n_branches, error) in runs.items():
        ref_frame, ref_metrics = references[case]
        row = {"n_terms_requested": n, "n_terms": n_branches, "case": case}
        row["prony_rms_log10E"] = error["rms_log10E"]
        row.update(
            run_comparison(
                result.frame, ref_frame, metrics, ref_metrics, m["levels"], m["unload_segment"]
            )
        )
        row.update({k: v for k, v in metrics.items() if k.startswith("T_recovery_")})
        row.update({"shape_fixity": metrics["shape_fixity"], "n_steps": result.n_steps})
        rows.append(row)
    # Wall times vary from run to run: they go to the timing log, not to n_study.csv.
    add_timings(run_s={f"N{n}_{case}": r[0].wall_time_s for (n, case), r in runs.items()})
    table = pd.DataFrame(rows)
    log.info("N study against %s:\n%s", reference_label, table.to_string())
    atomic_write_csv(snakemake.output.table, table)
    atomic_write_json(snakemake.output.metrics, n_study_summary(table, reference_label))
