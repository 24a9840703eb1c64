# Input functions of the rules (evaluated when the DAG is built, so they may refer to rules
# defined in the files included after this one).

from pathlib import Path

from smpvisco.core.provenance import code_digest


def script_code(name):
    """Digest of scripts/<name>.py and the package modules it imports: a rule carrying it as
    a parameter reruns when the science code it calls changes, not only its script."""
    return code_digest(Path(workflow.basedir) / "scripts" / f"{name}.py")


def checked_metrics(wildcards):
    """Every metrics file the tolerance checks read (truth comparisons only when configured)."""
    files = [
        rules.ingest_segments.output.metrics,
        rules.shift_mastercurve.output.metrics,
        rules.compute_spectrum.output.metrics,
        rules.discretise_prony.output.metrics,
        rules.predict_dma_sweep.output.metrics,
    ]
    if RUN.truth:
        files.append(rules.compare_with_truth.output.metrics)
    if RUN.strips:
        files += [
            rules.recovery_claims.output.metrics,
            rules.study_prony_terms.output.metrics,
        ]
    if RUN.membrane:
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
        "shift_fit": rules.shift_mastercurve.output.shift_fit,
        "extra_kramers_kronig": rules.check_consistency.output.kramers_kronig,
        "extra_superposition": rules.check_consistency.output.superposition,
    }
    if RUN.truth:
        named["truth"] = rules.compare_with_truth.output.metrics
    if RUN.strips:
        named.update(
            fig4=rules.plot_fig4.output.figure,
            fig5=rules.plot_fig5.output.figure,
            fig6=rules.plot_fig6.output.figure,
            recovery_claims=rules.recovery_claims.output.claims,
            n_study=rules.study_prony_terms.output.metrics,
        )
    if RUN.uncertainty:
        named.update(
            uncertainty=rules.uncertainty_bands.output.metrics,
            uncertainty_bands=rules.uncertainty_bands.output.bands,
            extra_uncertainty=rules.plot_uncertainty.output.figure,
        )
        if RUN.strip_bands:
            named.update(
                strip_uncertainty=rules.strip_bands.output.metrics,
                extra_uncertainty_strips=rules.plot_strip_bands.output.figure,
            )
    if RUN.membrane:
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
# Every rule is defined in every run; a rule belongs to the part of the workflow of its
# rules file (RUN, smpvisco.analysis.checks.run_config.RunPlan), or of RULE_PART where one rule of
# a file needs more. Rules of a part this run does not build are neither requested nor
# described in the report.
RULES_FILE_PART = {
    "recovery.smk": "strips",
    "evaluation.smk": "truth",
    "membrane.smk": "membrane",
    "uncertainty.smk": "uncertainty",
    "membrane_bands.smk": "membrane_bands",
}
RULE_PART = {}


def runs_in_this_run(rule):
    """Whether ``rule`` belongs to a part of the workflow this run builds."""
    part = RULES_FILE_PART.get(Path(rule.snakefile).name, "identification")
    return RUN.runs(part) and RUN.runs(RULE_PART.get(rule.name, "identification"))


def truth_file(wildcards):
    """The truth file of a virtual specimen, for the rules that compare with it or run on it."""
    if not RUN.truth:
        raise InputError(
            "config", "this target needs a virtual specimen's truth", "evaluation.truth"
        )
    return config["evaluation"]["truth"]


PART_SWITCH = {
    "strips": "stages.strips",
    "membrane": "stages.membrane",
    "uncertainty": "stages.uncertainty",
    "strip_bands": "stages.uncertainty and stages.strips",
    "membrane_bands": "stages.uncertainty and stages.membrane",
    "truth": "evaluation.truth",
}


def files_of_part(part, *files):
    """Input of a target rule: ``files`` when this run builds ``part``, else one line naming
    the config keys that switch it on."""

    def files_if_built(wildcards):
        if not RUN.runs(part):
            switch = PART_SWITCH[part]
            raise InputError(
                "config", f"this target is built only with {switch}", switch
            )
        return list(files)

    return files_if_built


def identification_bands(wildcards):
    """The bands Figs. 1-3 draw; none when the uncertainty stage does not run."""
    return rules.uncertainty_bands.output.bands if RUN.uncertainty else []


def strip_bands_of_figures(wildcards):
    """The bands Figs. 4-6 draw; none when the uncertainty stage does not run."""
    return rules.strip_bands.output.bands if RUN.strip_bands else []


def provenance_of_run(wildcards):
    """The provenance record of every job the report describes: each included rule with a
    `provenance` output, expanded over its wildcards (PROVENANCE_EXPANSIONS)."""
    files = []
    for candidate in workflow.rules:
        if (
            candidate.name == "build_report"
            or "provenance" not in candidate.output.keys()
            or not runs_in_this_run(candidate)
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
    """What `snakemake -j2` builds: every figure of the parts this run builds, the checks
    and the report (the one place where a run's targets are chosen)."""
    figures = [rules.plot_fig1, rules.plot_fig2, rules.plot_fig3]
    if RUN.strips:
        figures += [rules.plot_fig4, rules.plot_fig5, rules.plot_fig6]
    if RUN.membrane:
        figures += [rules.plot_fig7, rules.plot_fig8]
    if RUN.uncertainty:
        figures.append(rules.plot_uncertainty)
    if RUN.strip_bands:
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
    # (smpvisco.analysis.uncertainty.coverage_realisations); the strip bands themselves run for every route
    if not (RUN.strip_bands and replicates) or config["prony_least_squares"]["card"]:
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
