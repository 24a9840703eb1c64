# The final report: reports/report.html, one self-contained file.


rule build_report:
    input:
        unpack(report_inputs),
        provenance_records=provenance_of_run,
    output:
        report="reports/report.html",
        manifest="results/manifest.json",
        claim_bands="results/report/claim_bands.json",
        provenance="results/provenance/build_report.json",
    log:
        "logs/build_report.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("build_report"),
    script:
        "../../scripts/build_report.py"
