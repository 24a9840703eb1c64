# Bootstrap bands on the identification (parametric, from each file's measured noise:
# smpvisco.analysis.bootstrap) and, on a virtual specimen, the coverage of those bands
# against the truth (smpvisco.analysis.coverage). Replicate batches and coverage
# realisations are independent jobs: the units a cluster run fans out.

UNCERTAINTY = config["uncertainty"]
BOOTSTRAP_BATCHES = list(
    range(-(-UNCERTAINTY["replicates"] // UNCERTAINTY["replicates_per_job"]))
)
COVERAGE_REALISATIONS = list(range(UNCERTAINTY["coverage"]["realisations"]))


rule bootstrap_identification:
    input:
        segments=rules.ingest_segments.output.segments,
        report=rules.ingest_segments.output.report,
        master_curve=rules.shift_mastercurve.output.master_curve,
    output:
        replicates="results/uncertainty/replicates/batch_{batch}.json",
        provenance="results/provenance/bootstrap_identification_{batch}.json",
    log:
        "logs/bootstrap_identification_{batch}.log",
    wildcard_constraints:
        batch=r"\d+",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("bootstrap_identification"),
        identification=config_sections("mastercurve", "spectrum", "prony", "dma"),
        uncertainty=UNCERTAINTY,
    script:
        "../../scripts/bootstrap_identification.py"


rule uncertainty_bands:
    input:
        batches=expand(
            rules.bootstrap_identification.output.replicates, batch=BOOTSTRAP_BATCHES
        ),
        prony=rules.discretise_prony.output.prony,
        master_curve=rules.shift_mastercurve.output.master_curve,
        shift_fit=rules.shift_mastercurve.output.shift_fit,
        fit=rules.compute_spectrum.output.fit,
    output:
        bands="results/uncertainty/bands.json",
        metrics="results/uncertainty/metrics.json",
        provenance="results/provenance/uncertainty_bands.json",
    log:
        "logs/uncertainty_bands.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("uncertainty_bands"),
        identification=config_sections("mastercurve", "spectrum", "prony"),
        uncertainty=UNCERTAINTY,
    script:
        "../../scripts/uncertainty_bands.py"


rule plot_uncertainty:
    input:
        bands=rules.uncertainty_bands.output.bands,
    output:
        figure=report(
            "reports/figures/uncertainty.png",
            caption="../report/uncertainty.rst",
            category="Uncertainty",
        ),
        provenance="results/provenance/plot_uncertainty.json",
    log:
        "logs/plot_uncertainty.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("plot_uncertainty"),
        name=config["dataset"]["name"],
    script:
        "../../scripts/plot_uncertainty.py"


if config["evaluation"]["truth"]:

    rule coverage_realisation:
        input:
            truth=config["evaluation"]["truth"],
        output:
            realisation="results/coverage/realisation_{realisation}.json",
            provenance="results/provenance/coverage_realisation_{realisation}.json",
        log:
            "logs/coverage_realisation_{realisation}.log",
        wildcard_constraints:
            realisation=r"\d+",
        conda:
            "../envs/smpvisco.yaml"
        params:
            code=script_code("coverage_realisation"),
            identification=config_sections(
                "dataset", "ingest", "mastercurve", "spectrum", "prony", "dma"
            ),
            coverage=UNCERTAINTY["coverage"],
            refined_terms_factor=UNCERTAINTY["refined_terms_factor"],
        script:
            "../../scripts/coverage_realisation.py"

    rule coverage_table:
        input:
            realisations=expand(
                rules.coverage_realisation.output.realisation,
                realisation=COVERAGE_REALISATIONS,
            ),
        output:
            table=report(
                "results/coverage/coverage.csv",
                caption="../report/coverage.rst",
                category="Uncertainty",
            ),
            metrics="results/coverage/metrics.json",
            provenance="results/provenance/coverage_table.json",
        log:
            "logs/coverage_table.log",
        conda:
            "../envs/smpvisco.yaml"
        params:
            code=script_code("coverage_table"),
        script:
            "../../scripts/coverage_table.py"

    rule coverage:
        input:
            rules.coverage_table.output.table,
