# Xiao, Guo & Nguyen (RSC Adv. 2015) reproduced from raw DMA relaxation segments.
# Full run: `snakemake -j2`; one figure: `snakemake -j2 fig2`; checks: `snakemake -j2 check`.

import os

from snakemake.utils import min_version, validate

from smpvisco.mechanics.protocols import build_protocol, protocols_from_config

# Two jobs share two cores: one BLAS thread per job avoids oversubscription, which made the
# small dense solves of the identification chain 10-40 times slower.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

min_version("9.0")


# Relative to the project, so that `snakemake --directory DIR` works (see README).
configfile: os.path.join(workflow.basedir, "config.yaml")


# Protocols first: the package's schema check names the bad key and the problem, where
# Snakemake's validate can only say which segment fails its oneOf (kind) branches.
if "protocols" in config:
    protocols_from_config(config["protocols"])
if "protocol" in config.get("membrane", {}):
    build_protocol("protocol", config["membrane"]["protocol"], "config.yaml:membrane")
validate(config, schema="workflow/schemas/config.schema.yaml")


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/inputs.smk"
include: "workflow/rules/identification.smk"
include: "workflow/rules/figures.smk"


if config["stages"]["strips"]:

    include: "workflow/rules/recovery.smk"


if config["evaluation"]["truth"]:

    include: "workflow/rules/evaluation.smk"


if config["stages"]["membrane"]:

    include: "workflow/rules/membrane.smk"


# The bootstrap draws from the noise of raw time-domain segments (docs/uncertainty.md):
# frequency sweeps and given master curves have no such noise model yet (common.smk).
if UNCERTAINTY_RUNS:

    include: "workflow/rules/uncertainty.smk"


include: "workflow/rules/checks.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        final_targets,
