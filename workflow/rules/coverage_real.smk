# Coverage of the prediction bands on real data, without a truth: each isotherm left out of
# the whole identification and predicted by the others
# (smpvisco.analysis.uncertainty.coverage_real). An opt-in study: `snakemake coverage_real`.

# the report describes the default run, not this study
PROVENANCE_EXPANSIONS.update(coverage_real_study=[])


rule coverage_real_study:
    input:
        segments=rules.ingest_segments.output.segments,
        shift_factors=rules.shift_mastercurve.output.shift_factors,
        independent=config["evaluation"]["independent_shift_factors"] or [],
    output:
        coverage="results/coverage_real/coverage.json",
        folds="results/coverage_real/folds.json",
        provenance="results/provenance/coverage_real_study.json",
    log:
        "logs/coverage_real_study.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("coverage_real_study"),
        identification=config_sections(
            "mastercurve", "spectrum", "prony", "prony_least_squares"
        ),
        dataset_format=config["dataset"]["format"],
    script:
        "../../scripts/coverage_real_study.py"


rule coverage_real:
    input:
        rules.coverage_real_study.output.coverage,
