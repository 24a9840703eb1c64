"""Snakemake adapter: identified Prony card -> FE membrane programme and recovery."""

import json
import shutil
from pathlib import Path

from smpvisco.core.io import atomic_write_json
from smpvisco.core.progress import ThrottledProgress
from smpvisco.core.provenance import add_timings, pipeline_step
from smpvisco.fe.driver import run_membrane
from smpvisco.fe.stepping import FESolveError
from smpvisco.mechanics.protocols import build_protocol

# Wall-time entries of the FE metrics: they differ from run to run, so they go to the
# timing log and not to the artifact (byte-reproducible results/).
TIMING_KEYS = ("wall_time_s", "timers")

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

    try:
        metrics, _ = run_membrane(
            section,
            card,
            out_dir,
            mesh_key=section["mesh_key"],
            progress=progress,
            threads=snakemake.threads,
        )
    except FESolveError:
        # Snakemake deletes the outputs of a failed job: keep the last converged state.
        kept = out_dir.with_name(out_dir.name + "_failed")
        shutil.rmtree(kept, ignore_errors=True)
        shutil.copytree(out_dir, kept)
        log.error("membrane run failed; last converged state kept in %s", kept)
        raise
    add_timings(**{k: metrics[k] for k in TIMING_KEYS if k in metrics})
    atomic_write_json(
        snakemake.output.metrics, {k: v for k, v in metrics.items() if k not in TIMING_KEYS}
    )
    log.info("membrane: %s", metrics["recovery"])
