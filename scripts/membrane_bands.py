"""Snakemake adapter: the membrane runs of the replicate, workflow, refined and least-squares
cards -> noise and total bands of the claim-8 temperatures and hole aspect ratios."""

import json

import pandas as pd

from smpvisco.analysis.uncertainty.membrane_bands import (
    membrane_bands,
    membrane_predictions,
    resolution,
)
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step


def predictions(metrics_path, holes_path, segment):
    with open(metrics_path) as handle:
        metrics = json.load(handle)
    return membrane_predictions(metrics, pd.read_csv(holes_path), segment)


with pipeline_step(snakemake) as log:
    segment, inputs = snakemake.params.segment, snakemake.input
    replicates = [
        predictions(m, h, segment)
        for m, h in zip(inputs.replicate_metrics, inputs.replicate_holes, strict=True)
    ]
    # no least-squares run: the card's route has no model-form reference
    runs = {
        name: predictions(inputs[f"{name}_metrics"], inputs[f"{name}_holes"], segment)
        for name in ("card", "refined", "least_squares")
        if inputs[f"{name}_metrics"]
    }
    bands = membrane_bands(
        replicates,
        runs["card"],
        refined=runs["refined"],
        least_squares=runs.get("least_squares"),
        levels=snakemake.params.levels,
    )
    bands["resolution"] = resolution(
        pd.read_csv(inputs.card_steps), segment, snakemake.params.mesh_key
    )
    bands["replicates"] = dict(zip(map(str, snakemake.params.replicates), replicates, strict=True))
    bands["references"] = runs
    atomic_write_json(snakemake.output.bands, bands)
    log.info("membrane bands from %d replicate runs", bands["n_replicates"])
