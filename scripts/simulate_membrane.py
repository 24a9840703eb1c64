"""Snakemake adapter: identified Prony card -> FE membrane programme and recovery."""

import json
from pathlib import Path

from smpvisco.core.io import atomic_write_json
from smpvisco.core.progress import ThrottledProgress
from smpvisco.core.provenance import add_timings, pipeline_step
from smpvisco.fe.driver import run_membrane_job
from smpvisco.mechanics.protocols import build_protocol

with pipeline_step(snakemake) as log:
    section = snakemake.params.membrane
    card = json.loads(Path(snakemake.input.prony).read_text())
    out_dir = Path(snakemake.output.metrics).parent
    segments = build_protocol("membrane", section["protocol"]).segments
    durations = [s.duration_s for s in segments]
    console = ThrottledProgress(
        snakemake.rule, sum(durations) if None not in durations else None, interval_s=30.0
    )

    def progress(step):
        log.info("%s", step)
        console(step)

    metrics, timings = run_membrane_job(
        section,
        card,
        out_dir,
        mesh_key=section["mesh_key"],
        progress=progress,
        threads=snakemake.threads,
        log=log,
    )
    add_timings(**timings)
    atomic_write_json(snakemake.output.metrics, metrics)
    log.info("membrane: %s", metrics["recovery"])
