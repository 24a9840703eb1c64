# Input functions of the rules (evaluated when the DAG is built, so they may refer to rules
# defined in the files included after this one).

from pathlib import Path

from smpvisco.core.provenance import code_digest


def script_code(name):
    """Digest of scripts/<name>.py and the package modules it imports: a rule carrying it as
    a parameter reruns when the science code it calls changes, not only its script."""
    return code_digest(Path(workflow.basedir) / "scripts" / f"{name}.py")


def raw_relaxation_inputs(wildcards):
    """The raw files of the configured dataset: a folder of segment CSVs or one long table."""
    source = Path(config["dataset"]["path"])
    if config["dataset"]["format"] == "long":
        return [str(source)]
    files = sorted(source.glob(config["dataset"]["pattern"]))
    if not files:
        raise ValueError(
            f"config.yaml: dataset.path: no files matching "
            f"{config['dataset']['pattern']!r} in {source}"
        )
    return [str(f) for f in files]


def checked_metrics(wildcards):
    """Every metrics file the tolerance checks read (truth comparisons only when configured)."""
    files = [
        rules.ingest_segments.output.metrics,
        rules.shift_mastercurve.output.metrics,
        rules.compute_spectrum.output.metrics,
        rules.discretise_prony.output.metrics,
        rules.predict_dma_sweep.output.metrics,
    ]
    if config["evaluation"]["truth"]:
        files.append(rules.compare_with_truth.output.metrics)
    if config["stages"]["strips"]:
        files += [
            rules.recovery_claims.output.metrics,
            rules.study_prony_terms.output.metrics,
        ]
    if config["stages"]["membrane"]:
        files.append(rules.simulate_membrane.output.metrics)
    return files


def report_inputs(wildcards):
    """Figures and metrics the report shows; the truth comparison only when configured."""
    named = {
        "fig1": rules.plot_fig1.output.figure,
        "fig2": rules.plot_fig2.output.figure,
        "fig3": rules.plot_fig3.output.figure,
        "mastercurve": rules.shift_mastercurve.output.metrics,
        "prony": rules.discretise_prony.output.metrics,
        "dma": rules.predict_dma_sweep.output.metrics,
        "tolerances": rules.evaluate_tolerances.output.table,
        "consistency": rules.check_consistency.output.metrics,
        "extra_kramers_kronig": rules.check_consistency.output.kramers_kronig,
        "extra_superposition": rules.check_consistency.output.superposition,
    }
    if config["evaluation"]["truth"]:
        named["truth"] = rules.compare_with_truth.output.metrics
    if config["stages"]["strips"]:
        named.update(
            fig4=rules.plot_fig4.output.figure,
            fig5=rules.plot_fig5.output.figure,
            fig6=rules.plot_fig6.output.figure,
            recovery_claims=rules.recovery_claims.output.claims,
            n_study=rules.study_prony_terms.output.metrics,
        )
    if UNCERTAINTY_RUNS:
        named.update(
            uncertainty=rules.uncertainty_bands.output.metrics,
            uncertainty_bands=rules.uncertainty_bands.output.bands,
            extra_uncertainty=rules.plot_uncertainty.output.figure,
        )
        if STRIP_BANDS_RUN:
            named.update(
                strip_uncertainty=rules.strip_bands.output.metrics,
                extra_uncertainty_strips=rules.plot_strip_bands.output.figure,
            )
    if config["stages"]["membrane"]:
        named.update(
            fig7=rules.plot_fig7.output.figure,
            fig8=rules.plot_fig8.output.figure,
            membrane=rules.simulate_membrane.output.metrics,
        )
    return named


# Wildcard values of the jobs the report describes, keyed by the name of each of their
# rules: a list of wildcard dicts (an empty list leaves an opt-in study out). Rules with
# only the `case` wildcard get every strip case; rules files register the others here.
PROVENANCE_EXPANSIONS = {}
# The bootstrap has a noise model for every input format and replays the card of either
# route (smpvisco.analysis.bootstrap). The strip bands and the temperature-memory map widen
# by the reference cards of the card's route (bootstrap.reference_cards: a least-squares
# card has no model-form reference), so they run for every route when the strips do.
UNCERTAINTY_RUNS = config["stages"]["uncertainty"]
STRIP_BANDS_RUN = UNCERTAINTY_RUNS and config["stages"]["strips"]


def identification_bands(wildcards):
    """The bands Figs. 1-3 draw; none when the uncertainty stage does not run."""
    return rules.uncertainty_bands.output.bands if UNCERTAINTY_RUNS else []


def strip_bands_of_figures(wildcards):
    """The bands Figs. 4-6 draw; none when the uncertainty stage does not run."""
    return rules.strip_bands.output.bands if STRIP_BANDS_RUN else []


def provenance_of_run(wildcards):
    """The provenance record of every job the report describes: each included rule with a
    `provenance` output, expanded over its wildcards (PROVENANCE_EXPANSIONS)."""
    files = []
    for candidate in workflow.rules:
        if (
            candidate.name == "build_report"
            or "provenance" not in candidate.output.keys()
        ):
            continue
        # the proxy gives the path without the wildcard constraints
        path = getattr(rules, candidate.name).output.provenance
        if candidate.name in PROVENANCE_EXPANSIONS:
            values = PROVENANCE_EXPANSIONS[candidate.name]
        elif set(candidate.wildcard_names) - {"case"}:
            raise ValueError(
                f"provenance_of_run: unknown wildcards in {candidate.name}"
            )
        elif candidate.wildcard_names:
            values = [{"case": case} for case in RECOVERY_GROUPS["all"]]
        else:
            values = [{}]
        files += [path.format(**value) for value in values]
    return files


def protocol_family_of_case(wildcards):
    """Only the protocol family of one case, so that editing one family reruns only its jobs."""
    family = RECOVERY_PROTOCOLS[wildcards.case].family
    return {family: config["protocols"][family]}


def enabled_stages():
    """The optional stages config.yaml switches on (the identification chain always runs)."""
    return [name for name, on in config["stages"].items() if on]


def final_targets(wildcards):
    """What `snakemake -j2` builds: every figure of the enabled stages, checks, the report."""
    figures = [rules.plot_fig1, rules.plot_fig2, rules.plot_fig3]
    if config["stages"]["strips"]:
        figures += [rules.plot_fig4, rules.plot_fig5, rules.plot_fig6]
    if config["stages"]["membrane"]:
        figures += [rules.plot_fig7, rules.plot_fig8]
    if UNCERTAINTY_RUNS:
        figures.append(rules.plot_uncertainty)
        if STRIP_BANDS_RUN:
            figures.append(rules.plot_strip_bands)
    return [rule.output.figure for rule in figures] + [
        rules.evaluate_tolerances.output.table,
        rules.build_report.output.report,
    ]


def config_sections(*keys):
    """The named config sections: params of rules that run the identification chain in
    memory (bootstrap, coverage), so that they rerun exactly when those sections change.
    """
    return {key: config[key] for key in keys}


def strip_band_settings():
    """What the replicate strip runs need from the recovery section (bands, map)."""
    recovery = config["recovery"]
    return {
        "step_control": recovery.get("step_control", {}),
        "metrics": recovery["metrics"],
        "dual_pairs": {
            "separation": recovery["dual_separation"],
            "merge": recovery["dual_merge"],
        },
        "dual_threshold_strain": recovery["dual_threshold_strain"],
        "dual_measure": recovery["dual_measure"],
    }


def coverage_strip_settings():
    """The temperature-memory runs of the coverage study (None: not judged)."""
    replicates = config["uncertainty"]["coverage"]["strip_replicates"]
    # the coverage study judges the strips with the staircase's two references only
    # (smpvisco.analysis.coverage); the strip bands themselves run for every route
    if not (STRIP_BANDS_RUN and replicates) or config["prony_least_squares"]["card"]:
        return None
    family = config["recovery"]["claims"]["temperature_memory_family"]
    level = min(config["recovery"]["metrics"]["levels"])
    return {
        "family": {family: config["protocols"][family]},
        "settings": strip_band_settings(),
        "replicates": replicates,
        "n_branches": config["recovery"]["virtual"]["n_branches"],
        "key": f"T_recovery_{int(round(100 * level))}_C",
    }
