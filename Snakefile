# Xiao, Guo & Nguyen (RSC Adv. 2015) reproduced from raw DMA relaxation segments.
# Full run: `snakemake -j2`; one figure: `snakemake -j2 fig2`; checks: `snakemake -j2 check`.

import os
import sys

from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version, validate

from smpvisco.core.config_rules import check_config, complete_config, schema_error_line
from smpvisco.core.errors import InputError
from smpvisco.core.provenance import mark_manifest_stale
from smpvisco.core.workdir import claim_workdir, clear_stale_state
from smpvisco.mechanics.protocols import build_protocol, protocols_from_config

# Two jobs share two cores: one BLAS thread per job avoids oversubscription, which made the
# small dense solves of the identification chain 10-40 times slower.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

min_version("9.0")


# Relative to the project, so that `snakemake --directory DIR` works (see README). The
# reproduction config.yaml (the paper's layer) lies under every --configfile, unless that
# says `base: null`: then it stands alone on the schema's generic defaults (own data).
if config.get("base", "config.yaml") is not None:

    configfile: os.path.join(workflow.basedir, "config.yaml")


# Before the DAG, one line naming the key, nothing written. The protocols first: the
# package's schema check names the bad key and the problem, where Snakemake's validate can
# only say which segment fails its oneOf (kind) branches. Then the schema checks each key,
# and check_config the rules that tie keys together (dma.T_min < dma.T_max, the input
# paths exist, once inputs.smk has resolved them against the project).
try:
    if "protocols" in config:
        protocols_from_config(config["protocols"])
    if "protocol" in config.get("membrane", {}):
        build_protocol(
            "protocol", config["membrane"]["protocol"], "config.yaml:membrane"
        )
except InputError as error:
    sys.exit(f"InputError: {error}")
try:
    validate(config, schema="workflow/schemas/config.schema.yaml")
except WorkflowError as error:
    sys.exit(f"InputError: {schema_error_line(error)}")


include: "workflow/rules/inputs.smk"


try:
    check_config(complete_config(config))
except InputError as error:
    sys.exit(f"InputError: {error}")

# A run killed with SIGKILL leaves Snakemake's locks and partial files behind; when no
# other run of this workflow is alive here, they are stale and go before this run starts.
if claim_workdir():
    clear_stale_state()


onerror:
    # The artifacts of the previous run stay; the manifest says they are not this run's.
    mark_manifest_stale(
        "results/manifest.json",
        "a later run failed before finishing",
    )


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/identification.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/consistency.smk"


if config["stages"]["strips"]:

    include: "workflow/rules/recovery.smk"


if config["evaluation"]["truth"]:

    include: "workflow/rules/evaluation.smk"


if config["stages"]["membrane"]:

    include: "workflow/rules/membrane.smk"


# The bootstrap draws replicates from the measured noise of every input format
# (docs/uncertainty.md); the strip bands for every card route (common.smk).
if UNCERTAINTY_RUNS:

    include: "workflow/rules/uncertainty.smk"

    # opt-in (`snakemake membrane_bands`): the membrane protocol on replicate cards, widened
    # by the reference cards of the card's route (as the strip bands)
    if config["stages"]["membrane"]:

        include: "workflow/rules/membrane_bands.smk"


include: "workflow/rules/checks.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        final_targets,
