"""Snakemake adapter: raw DMA relaxation files -> validated, trimmed, resampled segments."""

from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.dataset import load_dataset

with pipeline_step(snakemake) as log:
    dataset, ingest = snakemake.params.dataset, snakemake.params.ingest
    frame, report = load_dataset(
        list(snakemake.input.raw), dataset["format"], {**dataset, **ingest}
    )
    for warning in report["warnings"]:
        log.warning("%s", warning)
    log.info("%d segments, %d resampled points", frame["segment"].nunique(), len(frame))
    atomic_write_csv(snakemake.output.segments, frame)
    atomic_write_json(snakemake.output.report, report)
    atomic_write_json(
        snakemake.output.metrics,
        {
            "n_segments": int(frame["segment"].nunique()),
            "n_points": int(len(frame)),
            "temperature_min_C": float(frame["temperature_C"].min()),
            "temperature_max_C": float(frame["temperature_C"].max()),
            "modulus_min_MPa": float(frame["modulus_MPa"].min()),
            "modulus_max_MPa": float(frame["modulus_MPa"].max()),
        },
    )
