"""Snakemake adapter: the membrane protocol on one mesh or one protocol variant of a study.

The same call as ``simulate_membrane`` (``smpvisco.fe.driver.run_membrane``); the rule gives
the ``membrane:`` section of the run (a study mesh added under its name, or a protocol
variant) and the mesh to use.
"""

import json
from pathlib import Path

from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import add_timings, pipeline_step
from smpvisco.fe.driver import run_membrane_job

with pipeline_step(snakemake) as log:
    card = json.loads(Path(snakemake.input.prony).read_text())
    metrics, timings = run_membrane_job(
        snakemake.params.membrane,
        card,
        Path(snakemake.output.metrics).parent,
        mesh_key=snakemake.params.mesh_key,
        progress=lambda step: log.info("%s", step),
        threads=snakemake.threads,
        log=log,
    )
    add_timings(**timings)
    atomic_write_json(snakemake.output.metrics, metrics)
    log.info("%s: %s", snakemake.params.mesh_key, metrics["recovery"])
