"""Snakemake adapter: raw DMA relaxation files -> validated, trimmed, resampled segments."""

from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.steps.ingest import ingest as ingest_step

with pipeline_step(snakemake) as log:
    ingested = ingest_step(snakemake.input.raw, snakemake.params.dataset, snakemake.params.ingest)
    for warning in ingested.report["warnings"]:
        log.warning("%s", warning)
    frame = ingested.frame
    log.info("%d segments, %d resampled points", frame["segment"].nunique(), len(frame))
    ingested.write(snakemake.output)
