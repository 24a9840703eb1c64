"""Snakemake adapter: assemble reports/report.html from the workflow's artifacts."""

import json
from pathlib import Path

import pandas as pd

from smpvisco.core.io import atomic_write_json, atomic_write_text
from smpvisco.core.provenance import pipeline_step, run_manifest
from smpvisco.reporting.choices_section import modelling_choices
from smpvisco.reporting.report import build_report
from smpvisco.reporting.report_inputs import ReportInputs
from smpvisco.reporting.specimens_section import comparison_section
from smpvisco.reporting.uncertainty_section import claim_band_metrics


def read_json(path):
    return json.loads(Path(path).read_text()) if path else {}


with pipeline_step(snakemake) as log:
    named = dict(snakemake.input.items())
    metrics = {
        name: read_json(named.get(name))
        for name in (
            "mastercurve",
            "prony",
            "dma",
            "truth",
            "recovery_claims",
            "n_study",
            "membrane",
            "uncertainty",
            "strip_uncertainty",
            "consistency",
            "shift_fit",
        )
    }
    # what the report says about the noise model and the reference cards of the bands
    bands = read_json(named.get("uncertainty_bands"))
    metrics["uncertainty_notes"] = {
        k: bands[k] for k in ("replicate_model", "references", "refined_terms") if k in bands
    }
    figures = {int(k[3:]): Path(v) for k, v in named.items() if k.startswith("fig")}
    extra_figures = {
        k.removeprefix("extra_"): Path(v) for k, v in named.items() if k.startswith("extra_")
    }
    # The opt-in mesh-convergence study (`snakemake mesh_convergence`, ~1.5 h) is shown when
    # it was run; it is no input of the report, so a default run never pulls it in.
    study = Path("results/membrane/convergence/summary.json")
    if study.exists():
        metrics["mesh_convergence"] = read_json(study)
        extra_figures["mesh_convergence"] = Path("reports/figures/mesh_convergence.png")
    # Likewise the opt-in membrane bands (`snakemake membrane_bands`): claim 8's band verdict.
    membrane_bands = Path("results/uncertainty/membrane_bands.json")
    if membrane_bands.exists():
        metrics["membrane_bands"] = read_json(membrane_bands)
    manifest = run_manifest([read_json(p) for p in snakemake.input.provenance_records])
    records = manifest["records"]
    config = snakemake.config
    inputs = ReportInputs(
        config=config,
        figures=figures,
        metrics={k: v for k, v in metrics.items() if v},
        tolerances=pd.read_csv(snakemake.input.tolerances).to_dict("records"),
        provenance=records,
        choices=modelling_choices(config),
        extra_figures=extra_figures,
        run=manifest["run"],
    )
    # Opt-in (report.compare_with): the claims of other specimens' finished runs beside ours.
    compare_with = (config.get("report") or {}).get("compare_with") or []
    if compare_with:
        section = comparison_section(
            compare_with, config["dataset"]["name"], inputs.metrics, config
        )
        inputs.extra_sections.append(("The paper's claims on other specimens", section))
    atomic_write_json(snakemake.output.manifest, manifest)
    atomic_write_json(snakemake.output.claim_bands, claim_band_metrics(inputs.metrics, config))
    atomic_write_text(snakemake.output.report, build_report(inputs))
    log.info("report with %d figures, %d provenance records", len(figures), len(records))
