# Strip shape-memory simulations (paper Sec. 2.2, Figs. 4-6): every protocol case on the
# identified material card; the same protocols on the truth material as a virtual experiment
# (only when config names a truth); the N study; claims 4-7; Figs. 4-6.

import re

from smpvisco.analysis.claims.cases import NO_CASES, case_groups

RECOVERY = (
    case_groups(config["protocols"], config["recovery"]) if RUN.strips else NO_CASES
)
RECOVERY_PROTOCOLS = RECOVERY.protocols
RECOVERY_GROUPS = RECOVERY.groups
RECOVERY_PROGRAMMING = RECOVERY.programming
RECOVERY_DUAL_PAIRS = RECOVERY.dual_pairs
RECOVERY_CASE_PATTERN = "|".join(re.escape(c) for c in RECOVERY_GROUPS["all"])
RULE_PART["simulate_virtual_experiment"] = "truth"


rule simulate_protocol:
    input:
        prony=rules.discretise_prony.output.prony,
    output:
        history="results/recovery/model/{case}/history.csv",
        metrics="results/recovery/model/{case}/metrics.json",
        snapshots="results/recovery/model/{case}/snapshots.json",
        provenance="results/provenance/simulate_protocol_{case}.json",
    log:
        "logs/simulate_protocol_{case}.log",
    benchmark:
        "logs/benchmarks/simulate_protocol_{case}.tsv"
    wildcard_constraints:
        case=RECOVERY_CASE_PATTERN,
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("simulate_protocol"),
        protocols=protocol_family_of_case,
        step_control=config["recovery"]["step_control"],
        convergence_step_factor=config["recovery"]["convergence_step_factor"],
        metrics=config["recovery"]["metrics"],
    script:
        "../../scripts/simulate_protocol.py"


rule simulate_virtual_experiment:
    input:
        truth=truth_file,
        validated=rules.validate_inputs.output.stamp,
    output:
        history="results/recovery/virtual/{case}/history.csv",
        metrics="results/recovery/virtual/{case}/metrics.json",
        snapshots="results/recovery/virtual/{case}/snapshots.json",
        provenance="results/provenance/simulate_virtual_experiment_{case}.json",
    log:
        "logs/simulate_virtual_experiment_{case}.log",
    benchmark:
        "logs/benchmarks/simulate_virtual_experiment_{case}.tsv"
    wildcard_constraints:
        case=RECOVERY_CASE_PATTERN,
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("simulate_protocol"),
        protocols=protocol_family_of_case,
        step_control=config["recovery"]["step_control"],
        convergence_step_factor=config["recovery"]["convergence_step_factor"],
        metrics=config["recovery"]["metrics"],
        n_branches=config["recovery"]["virtual"]["n_branches"],
    script:
        "../../scripts/simulate_protocol.py"


# virtual-experiment files of each group of cases; none without a truth
RECOVERY_VIRTUAL = {
    (artifact, group): (
        expand(getattr(rules.simulate_virtual_experiment.output, artifact), case=cases)
        if RUN.truth
        else []
    )
    for artifact in ("history", "metrics", "snapshots")
    for group, cases in RECOVERY_GROUPS.items()
}


rule study_prony_terms:
    input:
        master_curve=rules.shift_mastercurve.output.master_curve,
        shift_fit=rules.shift_mastercurve.output.shift_fit,
        fit=rules.compute_spectrum.output.fit,
        reference=RECOVERY_VIRTUAL["history", "n_study"],
    output:
        table="results/recovery/n_study.csv",
        metrics="results/recovery/n_study_metrics.json",
        provenance="results/provenance/study_prony_terms.json",
    log:
        "logs/study_prony_terms.log",
    benchmark:
        "logs/benchmarks/study_prony_terms.tsv"
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("study_prony_terms"),
        cases=RECOVERY_GROUPS["n_study"],
        n_terms=config["recovery"]["n_study"]["n_terms"],
        protocols=config["protocols"],
        step_control=config["recovery"]["step_control"],
        metrics=config["recovery"]["metrics"],
        prony=config["prony"],
        spectrum=config["spectrum"],
        T_ref=config["mastercurve"]["T_ref"],
    script:
        "../../scripts/study_prony_terms.py"


rule recovery_claims:
    input:
        histories=expand(
            rules.simulate_protocol.output.history, case=RECOVERY_GROUPS["all"]
        ),
        metrics=expand(
            rules.simulate_protocol.output.metrics, case=RECOVERY_GROUPS["all"]
        ),
        snapshots=expand(
            rules.simulate_protocol.output.snapshots, case=RECOVERY_GROUPS["all"]
        ),
        virtual_histories=RECOVERY_VIRTUAL["history", "all"],
        virtual_metrics=RECOVERY_VIRTUAL["metrics", "all"],
        virtual_snapshots=RECOVERY_VIRTUAL["snapshots", "all"],
    output:
        claims="results/recovery/claims.json",
        gaps="results/recovery/model_vs_virtual.csv",
        metrics="results/recovery/metrics.json",
        provenance="results/provenance/recovery_claims.json",
    log:
        "logs/recovery_claims.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("recovery_claims"),
        cases=RECOVERY_GROUPS["all"],
        programming=RECOVERY_PROGRAMMING,
        recovery=config["recovery"],
        paper_separation_C=config["paper"].get("dual_separation_C"),
        paper_merge_C=config["paper"].get("dual_merge_C"),
    script:
        "../../scripts/recovery_claims.py"


rule plot_fig4:
    input:
        histories=expand(
            rules.simulate_protocol.output.history, case=RECOVERY_GROUPS["tme"]
        ),
        snapshots=expand(
            rules.simulate_protocol.output.snapshots, case=RECOVERY_GROUPS["tme"]
        ),
        virtual_histories=RECOVERY_VIRTUAL["history", "tme"],
        virtual_snapshots=RECOVERY_VIRTUAL["snapshots", "tme"],
        bands=strip_bands_of_figures,
    output:
        figure=report(
            "reports/figures/fig4.png",
            caption="../report/fig4.rst",
            category="Shape memory",
        ),
        provenance="results/provenance/plot_fig4.json",
    log:
        "logs/plot_fig4.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("plot_fig4"),
        cases=RECOVERY_GROUPS["tme"],
        programming=RECOVERY_PROGRAMMING,
        recovery_segment=config["recovery"]["metrics"]["recovery_segment"],
        snapshot_segment=config["recovery"]["snapshot_segment"],
    script:
        "../../scripts/plot_fig4.py"


rule plot_fig5:
    input:
        history=expand(
            rules.simulate_protocol.output.history, case=RECOVERY_GROUPS["multi_stage"]
        ),
        virtual_history=RECOVERY_VIRTUAL["history", "multi_stage"],
        bands=strip_bands_of_figures,
    output:
        figure=report(
            "reports/figures/fig5.png",
            caption="../report/fig5.rst",
            category="Shape memory",
        ),
        provenance="results/provenance/plot_fig5.json",
    log:
        "logs/plot_fig5.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("plot_fig5"),
        cases=RECOVERY_GROUPS["multi_stage"],
        unload_segment=config["recovery"]["metrics"]["unload_segment"],
    script:
        "../../scripts/plot_fig5.py"


rule plot_fig6:
    input:
        histories=expand(
            rules.simulate_protocol.output.history, case=RECOVERY_GROUPS["dual"]
        ),
        virtual_histories=RECOVERY_VIRTUAL["history", "dual"],
        bands=strip_bands_of_figures,
    output:
        figure=report(
            "reports/figures/fig6.png",
            caption="../report/fig6.rst",
            category="Shape memory",
        ),
        provenance="results/provenance/plot_fig6.json",
    log:
        "logs/plot_fig6.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("plot_fig6"),
        cases=RECOVERY_GROUPS["dual"],
        pairs=RECOVERY_DUAL_PAIRS,
        separation_pair=config["recovery"]["dual_separation"],
        merge_pair=config["recovery"]["dual_merge"],
        threshold=config["recovery"]["dual_threshold_strain"],
        measure=config["recovery"]["dual_measure"],
        recovery_segment=config["recovery"]["metrics"]["recovery_segment"],
        paper_separation_C=config["paper"].get("dual_separation_C"),
        paper_merge_C=config["paper"].get("dual_merge_C"),
    script:
        "../../scripts/plot_fig6.py"


rule fig4:
    input:
        files_of_part("strips", rules.plot_fig4.output.figure),


rule fig5:
    input:
        files_of_part("strips", rules.plot_fig5.output.figure),


rule fig6:
    input:
        files_of_part("strips", rules.plot_fig6.output.figure),
