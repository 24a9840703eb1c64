"""Snakemake adapter: a master curve or frequency sweeps (CSV / xlsx / xls) -> the frame
results/segments/segments.csv holds for these formats, with the ingest report."""

from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.by_format import ingest_by_format

with pipeline_step(snakemake) as log:
    frame, report = ingest_by_format(
        list(snakemake.input.raw), snakemake.params.dataset, snakemake.params.ingest
    )
    log.info("%s input: %d curves, %d points", report["format"], report["n_segments"], len(frame))
    atomic_write_csv(snakemake.output.segments, frame)
    atomic_write_json(snakemake.output.report, report)
    atomic_write_json(
        snakemake.output.metrics, {k: v for k, v in report.items() if k not in ("files",)}
    )
