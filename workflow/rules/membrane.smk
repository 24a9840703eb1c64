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
        rules.plot_fig7.output.figure,


rule fig8:
    input:
        rules.plot_fig8.output.figure,
