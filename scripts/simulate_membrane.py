"""Snakemake adapter: identified Prony card -> FE membrane programme and recovery."""

import json
import shutil
from pathlib import Path

from smpvisco.core.provenance import pipeline_step
from smpvisco.fe.driver import run_membrane
from smpvisco.fe.stepping import FESolveError

with pipeline_step(snakemake) as log:
    section = snakemake.params.membrane
    card = json.loads(Path(snakemake.input.prony).read_text())
    out_dir = Path(snakemake.output.metrics).parent
    try:
        metrics, _ = run_membrane(
            section, card, out_dir, mesh_key=section["mesh_key"], progress=log.info
        )
    except FESolveError:
        # Snakemake deletes the outputs of a failed job: keep the last converged state.
        kept = out_dir.with_name(out_dir.name + "_failed")
        shutil.rmtree(kept, ignore_errors=True)
        shutil.copytree(out_dir, kept)
        log.error("membrane run failed; last converged state kept in %s", kept)
        raise
    log.info("membrane: %s", metrics["recovery"])
