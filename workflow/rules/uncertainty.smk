# Bootstrap bands on the identification (parametric, from the measured noise of each
# input format: smpvisco.analysis.uncertainty) and, on a virtual specimen, the coverage of
# those bands against the truth (smpvisco.analysis.uncertainty.coverage_realisations). Replicate batches and
# coverage realisations are independent jobs: the units a cluster run fans out.

UNCERTAINTY = config["uncertainty"]
# The replicates run the card of the configured route; the least-squares section only
# matters (and only reruns them) when it makes the card.
REPLICATE_SECTIONS = ("mastercurve", "spectrum", "prony") + (
    ("prony_least_squares",) if config["prony_least_squares"]["card"] else ()
)
BOOTSTRAP_BATCHES = list(
    range(-(-UNCERTAINTY["replicates"] // UNCERTAINTY["replicates_per_job"]))
)
COVERAGE_REALISATIONS = list(range(UNCERTAINTY["coverage"]["realisations"]))
# one truth (fixed) or one per realisation (ensemble); the truth's perturbation only
# matters, and only reruns the realisations, in ensemble mode
COVERAGE = {
    key: value
    for key, value in UNCERTAINTY["coverage"].items()
    if key != "truth_perturbation" or UNCERTAINTY["coverage"]["truths"] == "ensemble"
}
# the report describes the replicates of the default run, not the opt-in studies
PROVENANCE_EXPANSIONS.update(
    bootstrap_identification=[{"batch": b} for b in BOOTSTRAP_BATCHES],
    coverage_realisation=[],
    coverage_table=[],
)


rule bootstrap_identification:
    input:
        segments=rules.ingest_segments.output.segments,
        report=rules.ingest_segments.output.report,
        master_curve=rules.shift_mastercurve.output.master_curve,
        shift_factors=config["dataset"].get("shift_factors") or [],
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
        # no dma: the sweep of each replicate's card is predicted by uncertainty_bands
        identification=config_sections(*REPLICATE_SECTIONS),
        dataset_format=config["dataset"]["format"],
        uncertainty=UNCERTAINTY,
    script:
        "../../scripts/bootstrap_identification.py"


rule uncertainty_bands:
    input:
        batches=expand(
            rules.bootstrap_identification.output.replicates, batch=BOOTSTRAP_BATCHES
        ),
        prony=rules.discretise_prony.output.prony,
        prony_metrics=rules.discretise_prony.output.metrics,
        master_curve=rules.shift_mastercurve.output.master_curve,
        master_frequency=rules.shift_mastercurve.output.master_frequency,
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
        identification=config_sections(
            "mastercurve", "spectrum", "prony", "prony_least_squares", "dma"
        ),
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


rule coverage_realisation:
    input:
        truth=truth_file,
        validated=rules.validate_inputs.output.stamp,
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
            "dataset",
            "ingest",
            "mastercurve",
            "spectrum",
            "prony",
            "prony_least_squares",
            "dma",
        ),
        coverage=COVERAGE,
        refined_terms_factor=UNCERTAINTY["refined_terms_factor"],
        strips=coverage_strip_settings(),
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
        dispersion="results/coverage/dispersion.csv",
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
        files_of_part("truth", rules.coverage_table.output.table),


# The strip bands and the map run for every card route when the strips do.
STRIP_BATCHES = BOOTSTRAP_BATCHES[
    : -(-UNCERTAINTY["strips"]["replicates"] // UNCERTAINTY["replicates_per_job"])
]
MAP = UNCERTAINTY["strips"]["map"]
RULE_PART.update(
    simulate_replicate_strips="strip_bands",
    strip_bands="strip_bands",
    plot_strip_bands="strip_bands",
    coverage_realisation="truth",
    coverage_table="truth",
)
PROVENANCE_EXPANSIONS.update(
    simulate_replicate_strips=[{"batch": b} for b in STRIP_BATCHES],
    temperature_memory_map=[],
    plot_tm_map=[],
)


rule simulate_replicate_strips:
    input:
        replicates=rules.bootstrap_identification.output.replicates,
    output:
        strips="results/uncertainty/strips/batch_{batch}.json",
        provenance="results/provenance/simulate_replicate_strips_{batch}.json",
    log:
        "logs/simulate_replicate_strips_{batch}.log",
    wildcard_constraints:
        batch=r"\d+",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("simulate_replicate_strips"),
        protocols=config["protocols"],
        settings=strip_band_settings(),
    script:
        "../../scripts/simulate_replicate_strips.py"


rule strip_bands:
    input:
        batches=expand(
            rules.simulate_replicate_strips.output.strips, batch=STRIP_BATCHES
        ),
        prony=rules.discretise_prony.output.prony,
        prony_metrics=rules.discretise_prony.output.metrics,
        master_curve=rules.shift_mastercurve.output.master_curve,
        master_frequency=rules.shift_mastercurve.output.master_frequency,
        shift_fit=rules.shift_mastercurve.output.shift_fit,
        fit=rules.compute_spectrum.output.fit,
    output:
        bands="results/uncertainty/strip_bands.json",
        metrics="results/uncertainty/strip_metrics.json",
        provenance="results/provenance/strip_bands.json",
    log:
        "logs/strip_bands.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("strip_bands"),
        levels=UNCERTAINTY["levels"],
        identification=config_sections(
            "mastercurve", "spectrum", "prony", "prony_least_squares"
        ),
        refined_terms_factor=UNCERTAINTY["refined_terms_factor"],
        protocols=config["protocols"],
        settings=strip_band_settings(),
    script:
        "../../scripts/strip_bands.py"


rule temperature_memory_map:
    input:
        prony=rules.discretise_prony.output.prony,
        replicates=expand(
            rules.bootstrap_identification.output.replicates,
            batch=BOOTSTRAP_BATCHES[
                : -(-MAP["replicates"] // UNCERTAINTY["replicates_per_job"])
            ],
        ),
        prony_metrics=rules.discretise_prony.output.metrics,
        master_curve=rules.shift_mastercurve.output.master_curve,
        master_frequency=rules.shift_mastercurve.output.master_frequency,
        shift_fit=rules.shift_mastercurve.output.shift_fit,
        fit=rules.compute_spectrum.output.fit,
    output:
        table="results/uncertainty/tm_map_{rate}.csv",
        provenance="results/provenance/temperature_memory_map_{rate}.json",
    log:
        "logs/temperature_memory_map_{rate}.log",
    wildcard_constraints:
        rate=r"[0-9.]+",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("temperature_memory_map"),
        family=config["protocols"].get(
            config["recovery"]["claims"]["temperature_memory_family"]
        ),
        family_name=config["recovery"]["claims"]["temperature_memory_family"],
        parameter=config["recovery"]["claims"]["programming_parameter"],
        map=MAP,
        settings=strip_band_settings(),
        identification=config_sections(
            "mastercurve", "spectrum", "prony", "prony_least_squares"
        ),
        refined_terms_factor=UNCERTAINTY["refined_terms_factor"],
    script:
        "../../scripts/temperature_memory_map.py"


rule plot_strip_bands:
    input:
        bands=rules.strip_bands.output.bands,
    output:
        figure=report(
            "reports/figures/uncertainty_strips.png",
            caption="../report/uncertainty_strips.rst",
            category="Uncertainty",
        ),
        provenance="results/provenance/plot_strip_bands.json",
    log:
        "logs/plot_strip_bands.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("plot_strip_bands"),
        name=config["dataset"]["name"],
    script:
        "../../scripts/plot_strip_bands.py"


rule plot_tm_map:
    input:
        tables=expand(
            rules.temperature_memory_map.output.table,
            rate=MAP["heating_rates_C_per_min"],
        ),
    output:
        table="results/uncertainty/tm_map.csv",
        figure=report(
            "reports/figures/tm_map.png",
            caption="../report/tm_map.rst",
            category="Uncertainty",
        ),
        provenance="results/provenance/plot_tm_map.json",
    log:
        "logs/plot_tm_map.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("plot_tm_map"),
    script:
        "../../scripts/plot_tm_map.py"


rule tm_map:
    input:
        files_of_part("strip_bands", rules.plot_tm_map.output.figure),
