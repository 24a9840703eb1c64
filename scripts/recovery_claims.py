"""Snakemake adapter: claims 4-7 on the identified model and on the virtual experiment, and
the model-vs-virtual gap per protocol. Numbers and booleans only; the report decides."""

import json

import pandas as pd

from smpvisco.analysis.claims.recovery_claims import evaluate_claims, flat_metrics, run_comparison
from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.labels import MODEL_LABEL, VIRTUAL_LABEL
from smpvisco.core.provenance import pipeline_step


def by_case(cases, paths, read):
    return {case: read(path) for case, path in zip(cases, paths, strict=True)}


def read_json(path):
    return json.loads(open(path).read())


with pipeline_step(snakemake) as log:
    cases = snakemake.params.cases
    programming = snakemake.params.programming
    rec = snakemake.params.recovery
    m = rec["metrics"]
    measures = list(dict.fromkeys([rec["dual_measure"], "strain", "recovered_strain"]))
    reference = rec["claims"]["dual_reference_case"]
    sources = {"model": ("histories", "metrics", "snapshots")}
    if len(snakemake.input.virtual_histories):
        sources["virtual"] = ("virtual_histories", "virtual_metrics", "virtual_snapshots")

    loaded, claims, convergence = {}, {"model": None, "virtual": None}, {}
    for label, (h, mt, sn) in sources.items():
        frames = by_case(cases, getattr(snakemake.input, h), pd.read_csv)
        metrics = by_case(cases, getattr(snakemake.input, mt), read_json)
        snapshots = by_case(cases, getattr(snakemake.input, sn), read_json)
        loaded[label] = (frames, metrics)
        material = snapshots[next(iter(programming))]["material"]
        claims[label] = evaluate_claims(
            frames,
            metrics,
            {case: s["segments"] for case, s in snapshots.items()},
            spectrum_tau=material["tau_s"],
            spectrum_G=material["G_MPa"],
            programming=programming,
            multi_stage_case=rec["claims"]["multi_stage_case"],
            dual=dict(
                separation_pair=rec["dual_separation"],
                merge_pair=rec["dual_merge"],
                threshold=rec["dual_threshold_strain"],
                measures=measures,
                recovery_segment=m["recovery_segment"],
                paper_separation_C=snakemake.params.paper_separation_C,
                paper_merge_C=snakemake.params.paper_merge_C,
                reference_metrics=metrics[reference] if reference else None,
                levels=m["levels"],
            ),
            activation_level=min(m["levels"]),
            snapshot_segment=rec["snapshot_segment"],
            unload_segment=m["unload_segment"],
        )
        claims[label]["material"] = MODEL_LABEL if label == "model" else VIRTUAL_LABEL
        convergence[label] = {case: metrics[case]["convergence"] for case in cases}

    gaps = {}
    if "virtual" in loaded:
        (frames, metrics), (vframes, vmetrics) = loaded["model"], loaded["virtual"]
        for case in cases:
            gaps[case] = run_comparison(
                frames[case],
                vframes[case],
                metrics[case],
                vmetrics[case],
                m["levels"],
                m["unload_segment"],
            )
    else:
        log.info("no truth configured: claims on the identified model only")
    gap_table = pd.DataFrame([{"case": case, **g} for case, g in gaps.items()])
    if gap_table.empty:
        gap_table = pd.DataFrame(columns=["case"])
    result = {
        "settings": {
            "dual_threshold": rec["dual_threshold_strain"],
            "dual_measure": rec["dual_measure"],
            "dual_measures": measures,
            "levels": m["levels"],
            "activation_level": min(m["levels"]),
            "snapshot_segment": rec["snapshot_segment"],
            "dual_reference_case": reference,
            "paper_separation_C": snakemake.params.paper_separation_C,
            "paper_merge_C": snakemake.params.paper_merge_C,
        },
        "model": claims["model"],
        "virtual": claims["virtual"],
        "model_vs_virtual": gaps or None,
    }
    log.info("model vs virtual experiment:\n%s", gap_table.to_string())
    atomic_write_json(snakemake.output.claims, result)
    atomic_write_csv(snakemake.output.gaps, gap_table)
    atomic_write_json(snakemake.output.metrics, flat_metrics(claims, gaps, convergence))
