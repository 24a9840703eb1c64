"""Snakemake adapter: the membrane protocol on one mesh or one protocol variant of a study.

The same call as ``simulate_membrane`` (``smpvisco.fe.driver.run_membrane``); the rule gives
the ``membrane:`` section of the run (a study mesh added under its name, or a protocol
variant) and the mesh to use.
"""

import json
import shutil
from pathlib import Path

from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import add_timings, pipeline_step
from smpvisco.fe.driver import run_membrane
from smpvisco.fe.stepping import FESolveError

# wall times differ from run to run: to the timing log, not to the artifact
TIMING_KEYS = ("wall_time_s", "timers")

with pipeline_step(snakemake) as log:
    card = json.loads(Path(snakemake.input.prony).read_text())
    out_dir = Path(snakemake.output.metrics).parent
    try:
        metrics, _ = run_membrane(
            snakemake.params.membrane,
            card,
            out_dir,
            mesh_key=snakemake.params.mesh_key,
            progress=lambda step: log.info("%s", step),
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
    log.info("%s: %s", snakemake.params.mesh_key, metrics["recovery"])
