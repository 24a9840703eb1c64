# Physical consistency of the measurements: Kramers-Kronig (E' alone and E'' alone, each
# predicting the other) and thermorheological simplicity (van Gurp-Palmen, each isotherm's
# distance from the master curve). Warnings go to the log, the metrics and the report.


rule check_consistency:
    input:
        segments=rules.ingest_segments.output.segments,
        master_frequency=rules.shift_mastercurve.output.master_frequency,
        master_curve=rules.shift_mastercurve.output.master_curve,
    output:
        metrics="results/consistency/consistency.json",
        kramers_kronig="reports/figures/kramers_kronig.png",
        superposition="reports/figures/superposition.png",
        provenance="results/provenance/check_consistency.json",
    log:
        "logs/check_consistency.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("check_consistency"),
        dataset=config["dataset"]["name"],
    script:
        "../../scripts/check_consistency.py"
