"""Snakemake adapter: read every input of the run and write the stamp the other jobs need."""

from smpvisco.analysis.checks.inputs import validate_run_inputs
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step

with pipeline_step(snakemake) as log:
    params = snakemake.params
    config = {
        "dataset": params.dataset,
        "ingest": params.ingest,
        "mastercurve": {"T_ref": params.T_ref},
        "evaluation": {"truth": str(snakemake.input.truth) if snakemake.input.truth else None},
    }
    stamp = validate_run_inputs(config, list(snakemake.input.raw))
    for warning in stamp["warnings"]:
        log.warning("%s", warning)
    atomic_write_json(snakemake.output.stamp, stamp)
