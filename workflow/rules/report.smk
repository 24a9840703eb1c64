# The final report: reports/report.html, one self-contained file.


def provenance_of_run(wildcards):
    """The provenance record of every job the report describes: each included rule with a
    `provenance` output, over every strip case for the per-case rules."""
    files = []
    for rule in workflow.rules:
        if rule.name == "build_report" or "provenance" not in rule.output.keys():
            continue
        path = getattr(rules, rule.name).output.provenance  # without wildcard constraints
        if set(rule.wildcard_names) - {"case"}:
            raise ValueError(f"provenance_of_run: rule {rule.name} has unknown wildcards")
        files += expand(path, case=RECOVERY_GROUPS["all"]) if rule.wildcard_names else [path]
    return files


rule build_report:
    input:
        unpack(report_inputs),
        provenance_records=provenance_of_run,
    output:
        report="reports/report.html",
        manifest="results/manifest.json",
        provenance="results/provenance/build_report.json",
    log:
        "logs/build_report.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("build_report"),
    script:
        "../../scripts/build_report.py"
