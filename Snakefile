# Xiao, Guo & Nguyen (RSC Adv. 2015) reproduced from raw DMA relaxation data.
# Full run: `snakemake -j2`; one figure: `snakemake -j2 fig2`; checks: `snakemake -j2 check`.

import os
import sys

from snakemake.utils import min_version

from smpvisco.analysis.checks.run_config import prepare_config
from smpvisco.core.errors import InputError
from smpvisco.core.provenance import mark_manifest_stale
from smpvisco.core.workdir import claim_workdir, clear_stale_state

min_version("9.0")
# one BLAS thread per job: two jobs share two cores
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")


# config.yaml (the reproduction) lies under every --configfile that does not say `base: null`
if config.get("base", "config.yaml") is not None:

    configfile: os.path.join(workflow.basedir, "config.yaml")


try:
    RUN = prepare_config(config, workflow.basedir)
except InputError as error:
    sys.exit(f"InputError: {error}")

# alone in this workdir: the locks and partial files of a killed run go
if claim_workdir():
    clear_stale_state()


onerror:
    mark_manifest_stale("results/manifest.json", "a later run failed before finishing")


report: "workflow/report/workflow.rst"


include: "workflow/rules/inputs.smk"
include: "workflow/rules/common.smk"
include: "workflow/rules/identification.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/consistency.smk"
include: "workflow/rules/recovery.smk"
include: "workflow/rules/evaluation.smk"
include: "workflow/rules/membrane.smk"
include: "workflow/rules/uncertainty.smk"
include: "workflow/rules/coverage_real.smk"
include: "workflow/rules/membrane_bands.smk"
include: "workflow/rules/checks.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        final_targets,
