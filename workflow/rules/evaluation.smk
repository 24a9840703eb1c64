# Evaluation against the virtual specimen's truth (only when config names a truth file).


rule compare_with_truth:
    input:
        truth=truth_file,
        shift_factors=rules.shift_mastercurve.output.shift_factors,
        shift_fit=rules.shift_mastercurve.output.shift_fit,
        master_curve=rules.shift_mastercurve.output.master_curve,
        spectrum=rules.compute_spectrum.output.spectrum,
        prony=rules.discretise_prony.output.prony,
        sweep=rules.predict_dma_sweep.output.sweep,
    output:
        metrics="results/evaluation/identification_vs_truth.json",
        provenance="results/provenance/compare_with_truth.json",
    log:
        "logs/compare_with_truth.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("compare_with_truth"),
        dma=config["dma"],
    script:
        "../../scripts/compare_with_truth.py"
