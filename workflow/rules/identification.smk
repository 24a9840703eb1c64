# Identification chain: raw DMA segments -> master curve -> spectrum -> Prony -> DMA sweep.
# validate_inputs reads every input file of the run first; every rule that reads raw data
# or starts a chain waits for its stamp, so a bad input stops the run before any artifact
# is written.  (Not ancient(): Snakemake then skips the other rerun triggers of a job whose
# ancient input is being remade, so a changed parameter or raw file would go unnoticed.
# The price: a change that reruns this check, e.g. of T_ref, reruns ingest_segments and
# the virtual experiments too.)

from smpvisco.core.config_rules import has_paper_layer


rule validate_inputs:
    input:
        raw=raw_dataset_inputs,
        sweep=config["dataset"]["temperature_sweep"] or [],
        truth=config["evaluation"]["truth"] or [],
    output:
        stamp="results/validated.json",
        provenance="results/provenance/validate_inputs.json",
    log:
        "logs/validate_inputs.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("validate_inputs"),
        dataset=config["dataset"],
        ingest=config["ingest"],
        T_ref=config["mastercurve"]["T_ref"],
    script:
        "../../scripts/validate_inputs.py"


rule ingest_segments:
    input:
        raw=raw_dataset_inputs,
        validated=rules.validate_inputs.output.stamp,
    output:
        segments="results/segments/segments.csv",
        report="results/segments/ingest_report.json",
        metrics="results/segments/metrics.json",
        provenance="results/provenance/ingest_segments.json",
    log:
        "logs/ingest_segments.log",
    benchmark:
        "logs/benchmarks/ingest_segments.tsv"
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code(INGEST_SCRIPT),
        dataset=config["dataset"],
        ingest=config["ingest"],
    script:
        f"../../scripts/{INGEST_SCRIPT}.py"


rule shift_mastercurve:
    input:
        segments=rules.ingest_segments.output.segments,
        shift_factors=config["dataset"].get("shift_factors") or [],
        validated=rules.validate_inputs.output.stamp,
    output:
        shift_factors=report(
            "results/mastercurve/shift_factors.csv",
            caption="../report/shift_factors.rst",
            category="Identification",
        ),
        shift_fit="results/mastercurve/shift_fit.json",
        master_curve="results/mastercurve/master_curve.csv",
        master_frequency="results/mastercurve/master_curve_frequency.csv",
        metrics="results/mastercurve/metrics.json",
        provenance="results/provenance/shift_mastercurve.json",
    log:
        "logs/shift_mastercurve.log",
    benchmark:
        "logs/benchmarks/shift_mastercurve.tsv"
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("shift_mastercurve"),
        mastercurve=config["mastercurve"],
        dataset_format=config["dataset"]["format"],
    script:
        "../../scripts/shift_mastercurve.py"


rule compute_spectrum:
    input:
        master_curve=rules.shift_mastercurve.output.master_curve,
        validated=rules.validate_inputs.output.stamp,
    output:
        spectrum="results/spectrum/spectrum.csv",
        fit="results/spectrum/log_polynomial.json",
        metrics="results/spectrum/metrics.json",
        provenance="results/provenance/compute_spectrum.json",
    log:
        "logs/compute_spectrum.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("compute_spectrum"),
        spectrum=config["spectrum"],
        E_eq_rule=config["prony"]["E_eq_rule"],
    script:
        "../../scripts/compute_spectrum.py"


rule discretise_prony:
    input:
        master_curve=rules.shift_mastercurve.output.master_curve,
        shift_fit=rules.shift_mastercurve.output.shift_fit,
        shift_factors=rules.shift_mastercurve.output.shift_factors,
        master_frequency=rules.shift_mastercurve.output.master_frequency,
        fit=rules.compute_spectrum.output.fit,
        validated=rules.validate_inputs.output.stamp,
    output:
        prony="results/prony/prony.json",
        table=report(
            "results/prony/prony.csv",
            caption="../report/prony.rst",
            category="Identification",
        ),
        abaqus="results/prony/abaqus_viscoelastic.inp",
        abaqus_utrs="results/prony/abaqus_utrs.f",
        ansys="results/prony/ansys_prony.mac",
        lsdyna="results/prony/lsdyna_mat076.k",
        card_json="results/prony/card.json",
        shift_table="results/prony/shift_table.csv",
        rms_vs_n="results/prony/rms_vs_n.csv",
        metrics="results/prony/metrics.json",
        provenance="results/provenance/discretise_prony.json",
    log:
        "logs/discretise_prony.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("discretise_prony"),
        prony=config["prony"],
        least_squares=config["prony_least_squares"],
        spectrum=config["spectrum"],
        T_ref=config["mastercurve"]["T_ref"],
        selected_fit=config["mastercurve"]["selected_fit"],
        dataset=config["dataset"]["name"],
        paper=has_paper_layer(config),
    script:
        "../../scripts/discretise_prony.py"


rule predict_dma_sweep:
    input:
        prony=rules.discretise_prony.output.prony,
        shift_factors=rules.shift_mastercurve.output.shift_factors,
        measured=config["dataset"]["temperature_sweep"] or [],
        validated=rules.validate_inputs.output.stamp,
    output:
        sweep="results/dma_sweep/sweep.csv",
        metrics="results/dma_sweep/metrics.json",
        provenance="results/provenance/predict_dma_sweep.json",
    log:
        "logs/predict_dma_sweep.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("predict_dma_sweep"),
        dma=config["dma"],
    script:
        "../../scripts/predict_dma_sweep.py"
