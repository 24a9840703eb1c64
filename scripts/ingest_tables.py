"""Snakemake adapter: a master curve or frequency sweeps (CSV / xlsx / xls) -> the frame
results/segments/segments.csv holds for these formats, with the ingest report."""

from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.steps.ingest import ingest as ingest_step

with pipeline_step(snakemake) as log:
    ingested = ingest_step(snakemake.input.raw, snakemake.params.dataset, snakemake.params.ingest)
    report = ingested.report
    log.info(
        "%s input: %d curves, %d points",
        report["format"],
        report["n_segments"],
        len(ingested.frame),
    )
    ingested.write(snakemake.output)
