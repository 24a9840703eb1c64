# --- Opt-in: bands on the membrane's claim-8 temperatures (`snakemake -j1 membrane_bands`) --
# The FE protocol on the cards of the first uncertainty.membrane.replicates replicates and on
# the refined and least-squares cards (smpvisco.analysis.uncertainty.membrane_bands); about 75 s of CPU
# per card on the default mesh. Each card is its own job, so a cluster fans them out.

# at most the replicates the bootstrap draws, as for the strip bands (an opt-in study must
# not refuse a default run that lowers uncertainty.replicates)
MEMBRANE_REPLICATES = list(
    range(min(UNCERTAINTY["membrane"]["replicates"], UNCERTAINTY["replicates"]))
)
MEMBRANE_REPLICATE_CARDS = [f"replicate_{r}" for r in MEMBRANE_REPLICATES]
# the reference cards of the card's route (bootstrap.reference_cards): a least-squares card
# has a refined one (discretisation) and no model-form reference
MEMBRANE_MODEL_FORM = not config["prony_least_squares"]["card"]
MEMBRANE_REFERENCES = ["refined"] + (["least_squares"] if MEMBRANE_MODEL_FORM else [])
PROVENANCE_EXPANSIONS.update(
    membrane_replicate_card=[],
    membrane_reference_cards=[],
    simulate_membrane_card=[],
    collect_membrane_bands=[],
)


rule membrane_replicate_card:
    input:
        # the bootstrap batch that holds the replicate
        replicates=lambda wildcards: rules.bootstrap_identification.output.replicates.format(
            batch=int(wildcards.replicate) // UNCERTAINTY["replicates_per_job"]
        ),
    output:
        card="results/uncertainty/membrane/cards/replicate_{replicate}.json",
        provenance="results/provenance/membrane_replicate_card_{replicate}.json",
    log:
        "logs/membrane_replicate_card_{replicate}.log",
    wildcard_constraints:
        replicate=r"\d+",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("membrane_replicate_card"),
    script:
        "../../scripts/membrane_replicate_card.py"


rule membrane_reference_cards:
    input:
        master_curve=rules.shift_mastercurve.output.master_curve,
        master_frequency=rules.shift_mastercurve.output.master_frequency,
        shift_fit=rules.shift_mastercurve.output.shift_fit,
        fit=rules.compute_spectrum.output.fit,
        prony_metrics=rules.discretise_prony.output.metrics,
    output:
        cards=expand(
            "results/uncertainty/membrane/cards/{name}.json", name=MEMBRANE_REFERENCES
        ),
        provenance="results/provenance/membrane_reference_cards.json",
    log:
        "logs/membrane_reference_cards.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("membrane_reference_cards"),
        identification=config_sections(
            "mastercurve", "spectrum", "prony", "prony_least_squares"
        ),
        refined_terms_factor=UNCERTAINTY["refined_terms_factor"],
        names=MEMBRANE_REFERENCES,
    script:
        "../../scripts/membrane_reference_cards.py"


rule simulate_membrane_card:
    input:
        prony="results/uncertainty/membrane/cards/{card}.json",
    output:
        metrics="results/uncertainty/membrane/{card}/metrics.json",
        holes="results/uncertainty/membrane/{card}/holes.csv",
        steps="results/uncertainty/membrane/{card}/steps.csv",
        provenance="results/provenance/simulate_membrane_card_{card}.json",
    log:
        "logs/simulate_membrane_card_{card}.log",
    benchmark:
        "logs/benchmarks/simulate_membrane_card_{card}.tsv"
    wildcard_constraints:
        card=r"replicate_\d+|refined|least_squares",
    conda:
        "../envs/smpvisco.yaml"
    threads: config["membrane"]["solver"]["threads"]
    params:
        code=script_code("membrane_convergence_run"),
        membrane=MEMBRANE_RUN,
        mesh_key=config["membrane"]["mesh_key"],
    script:
        "../../scripts/membrane_convergence_run.py"


rule collect_membrane_bands:
    input:
        replicate_metrics=expand(
            rules.simulate_membrane_card.output.metrics, card=MEMBRANE_REPLICATE_CARDS
        ),
        replicate_holes=expand(
            rules.simulate_membrane_card.output.holes, card=MEMBRANE_REPLICATE_CARDS
        ),
        refined_metrics=rules.simulate_membrane_card.output.metrics.format(
            card="refined"
        ),
        refined_holes=rules.simulate_membrane_card.output.holes.format(card="refined"),
        least_squares_metrics=(
            rules.simulate_membrane_card.output.metrics.format(card="least_squares")
            if MEMBRANE_MODEL_FORM
            else []
        ),
        least_squares_holes=(
            rules.simulate_membrane_card.output.holes.format(card="least_squares")
            if MEMBRANE_MODEL_FORM
            else []
        ),
        card_metrics=rules.simulate_membrane.output.metrics,
        card_holes=rules.simulate_membrane.output.holes,
        card_steps=rules.simulate_membrane.output.steps,
    output:
        bands="results/uncertainty/membrane_bands.json",
        provenance="results/provenance/collect_membrane_bands.json",
    log:
        "logs/collect_membrane_bands.log",
    conda:
        "../envs/smpvisco.yaml"
    params:
        code=script_code("membrane_bands"),
        levels=UNCERTAINTY["levels"],
        segment=config["membrane"]["recovery_segment"],
        mesh_key=config["membrane"]["mesh_key"],
        replicates=MEMBRANE_REPLICATES,
    script:
        "../../scripts/membrane_bands.py"


rule membrane_bands:
    input:
        files_of_part("membrane_bands", rules.collect_membrane_bands.output.bands),
