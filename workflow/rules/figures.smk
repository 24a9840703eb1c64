# One plotting rule per paper figure, and a short target rule `figN` for each.
# With the uncertainty stage on, Figs. 1-6 also draw the bootstrap bands.


rule plot_fig1:
    input:
        master_curve=rules.shift_mastercurve.output.master_curve,
        prony=rules.discretise_prony.output.prony,
        bands=identification_bands,
    output:
        figure=report(
            "reports/figures/fig1.png",
            caption="../report/fig1.rst",
            category="Identification",
        ),
        provenance="results/provenance/plot_fig1.json",
    log:
        "logs/plot_fig1.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("plot_fig1"),
        dataset=config["dataset"]["name"],
    script:
        "../../scripts/plot_fig1.py"


rule plot_fig2:
    input:
        shift_factors=rules.shift_mastercurve.output.shift_factors,
        shift_fit=rules.shift_mastercurve.output.shift_fit,
        bands=identification_bands,
    output:
        figure=report(
            "reports/figures/fig2.png",
            caption="../report/fig2.rst",
            category="Identification",
        ),
        provenance="results/provenance/plot_fig2.json",
    log:
        "logs/plot_fig2.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("plot_fig2"),
        paper_shift=config["paper"].get("shift_polynomial"),
    script:
        "../../scripts/plot_fig2.py"


rule plot_fig3:
    input:
        sweep=rules.predict_dma_sweep.output.sweep,
        measured=config["dataset"]["temperature_sweep"] or [],
        bands=identification_bands,
    output:
        figure=report(
            "reports/figures/fig3.png",
            caption="../report/fig3.rst",
            category="Identification",
        ),
        provenance="results/provenance/plot_fig3.json",
    log:
        "logs/plot_fig3.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("plot_fig3"),
        dma=config["dma"],
        dataset=config["dataset"]["name"],
    script:
        "../../scripts/plot_fig3.py"


rule fig1:
    input:
        rules.plot_fig1.output.figure,


rule fig2:
    input:
        rules.plot_fig2.output.figure,


rule fig3:
    input:
        rules.plot_fig3.output.figure,
