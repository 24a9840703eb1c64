# Finite-element membrane with a periodic array of holes (paper Figs. 7 and 8).


rule simulate_membrane:
    input:
        prony=rules.discretise_prony.output.prony,
    output:
        mesh="results/membrane/mesh.vtu",
        series="results/membrane/membrane.xdmf",
        series_data="results/membrane/membrane.h5",
        steps="results/membrane/steps.csv",
        holes="results/membrane/holes.csv",
        snapshots="results/membrane/snapshots.csv",
        switches="results/membrane/branch_switches.json",
        metrics="results/membrane/metrics.json",
        provenance="results/provenance/simulate_membrane.json",
    log:
        "logs/simulate_membrane.log",
    benchmark:
        "logs/benchmarks/simulate_membrane.tsv"
    conda:
        "../envs/smpvisco.yaml"
    threads: config["membrane"]["solver"]["threads"]
    params:
        code=script_code("simulate_membrane"),
        membrane=config["membrane"],
    script:
        "../../scripts/simulate_membrane.py"


rule plot_fig7:
    input:
        validated=rules.validate_inputs.output.stamp,
    output:
        figure=report(
            "reports/figures/fig7.png",
            caption="../report/fig7.rst",
            category="Membrane",
        ),
        provenance="results/provenance/plot_fig7.json",
    log:
        "logs/plot_fig7.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("plot_fig7"),
        membrane=config["membrane"],
    script:
        "../../scripts/plot_fig7.py"


rule plot_fig8:
    input:
        series=rules.simulate_membrane.output.series,
        series_data=rules.simulate_membrane.output.series_data,
        snapshots=rules.simulate_membrane.output.snapshots,
        holes=rules.simulate_membrane.output.holes,
        metrics=rules.simulate_membrane.output.metrics,
    output:
        figure=report(
            "reports/figures/fig8.png",
            caption="../report/fig8.rst",
            category="Membrane",
        ),
        provenance="results/provenance/plot_fig8.json",
    log:
        "logs/plot_fig8.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("plot_fig8"),
        membrane=config["membrane"],
        paper_sequence=config["paper"].get("membrane_sequence_C"),
    script:
        "../../scripts/plot_fig8.py"


rule fig7:
    input:
        files_of_part("membrane", rules.plot_fig7.output.figure),


rule fig8:
    input:
        files_of_part("membrane", rules.plot_fig8.output.figure),


# --- Opt-in studies of claim 8 (not in the default run) ------------------------------------
# `snakemake -j1 mesh_convergence`: the protocol on each mesh of membrane.convergence (about
# 1 h of CPU, 46 min of it the 8,192-hexahedra mesh as last measured, before the kernel's
# inlining); `snakemake -j2 onset_sensitivity`: protocol
# variants on the default mesh (smpvisco.analysis.studies.onset_variants; the table:
# smpvisco.analysis.studies.onset_sensitivity).
from smpvisco.analysis.studies import onset_variants

MESH_STUDY = config["membrane"]["convergence"]
ONSET_VARIANTS = list(onset_variants.VARIANTS)
# the study list is left out of the runs' params: adding a study mesh reruns no run
MEMBRANE_RUN = {k: v for k, v in config["membrane"].items() if k != "convergence"}
PROVENANCE_EXPANSIONS.update(
    simulate_membrane_mesh=[],
    membrane_convergence=[],
    simulate_membrane_variant=[],
    membrane_onset_sensitivity=[],
)


rule simulate_membrane_mesh:
    input:
        prony=rules.discretise_prony.output.prony,
    output:
        metrics="results/membrane/convergence/{mesh}/metrics.json",
        steps="results/membrane/convergence/{mesh}/steps.csv",
        holes="results/membrane/convergence/{mesh}/holes.csv",
        provenance="results/provenance/simulate_membrane_mesh_{mesh}.json",
    log:
        "logs/simulate_membrane_mesh_{mesh}.log",
    benchmark:
        "logs/benchmarks/simulate_membrane_mesh_{mesh}.tsv"
    wildcard_constraints:
        mesh="|".join(MESH_STUDY["meshes"]),
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("membrane_convergence_run"),
        membrane=lambda wildcards: {
            **MEMBRANE_RUN,
            wildcards.mesh: MESH_STUDY["meshes"][wildcards.mesh],
        },
        mesh_key=lambda wildcards: wildcards.mesh,
    script:
        "../../scripts/membrane_convergence_run.py"


rule membrane_convergence:
    input:
        metrics=expand(
            rules.simulate_membrane_mesh.output.metrics, mesh=MESH_STUDY["meshes"]
        ),
        steps=expand(
            rules.simulate_membrane_mesh.output.steps, mesh=MESH_STUDY["meshes"]
        ),
    output:
        table=report(
            "results/membrane/convergence/convergence.csv",
            caption="../report/mesh_convergence.rst",
            category="Membrane",
        ),
        summary="results/membrane/convergence/summary.json",
        figure="reports/figures/mesh_convergence.png",
        provenance="results/provenance/membrane_convergence.json",
    log:
        "logs/membrane_convergence.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("membrane_convergence"),
        membrane=config["membrane"],
        names=list(MESH_STUDY["meshes"]),
        paper_sequence=config["paper"].get("membrane_sequence_C"),
    script:
        "../../scripts/membrane_convergence.py"


rule mesh_convergence:
    input:
        files_of_part(
            "membrane",
            rules.membrane_convergence.output.table,
            rules.membrane_convergence.output.figure,
        ),


rule simulate_membrane_variant:
    input:
        prony=rules.discretise_prony.output.prony,
    output:
        metrics="results/membrane/onset/{variant}/metrics.json",
        holes="results/membrane/onset/{variant}/holes.csv",
        provenance="results/provenance/simulate_membrane_variant_{variant}.json",
    log:
        "logs/simulate_membrane_variant_{variant}.log",
    benchmark:
        "logs/benchmarks/simulate_membrane_variant_{variant}.tsv"
    wildcard_constraints:
        variant="|".join(ONSET_VARIANTS),
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("membrane_convergence_run"),
        membrane=lambda wildcards: onset_variants.variant_section(
            MEMBRANE_RUN, **onset_variants.VARIANTS[wildcards.variant]
        ),
        mesh_key=config["membrane"]["mesh_key"],
    script:
        "../../scripts/membrane_convergence_run.py"


rule membrane_onset_sensitivity:
    input:
        metrics=expand(
            rules.simulate_membrane_variant.output.metrics, variant=ONSET_VARIANTS
        ),
        holes=expand(
            rules.simulate_membrane_variant.output.holes, variant=ONSET_VARIANTS
        ),
    output:
        table="results/membrane/onset/onset_sensitivity.csv",
        provenance="results/provenance/membrane_onset_sensitivity.json",
    log:
        "logs/membrane_onset_sensitivity.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("membrane_convergence_onset"),
        membrane=config["membrane"],
        variants=ONSET_VARIANTS,
    script:
        "../../scripts/membrane_convergence_onset.py"


rule onset_sensitivity:
    input:
        files_of_part("membrane", rules.membrane_onset_sensitivity.output.table),
