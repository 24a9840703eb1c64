"""Snakemake adapter: evaluate tests/tolerances.yaml on the current artifacts."""

from smpvisco.analysis.checks.tolerances import (
    evaluate,
    format_table,
    load_checks,
    not_applicable_reasons,
)
from smpvisco.core.io import atomic_write_csv
from smpvisco.core.provenance import pipeline_step

with pipeline_step(snakemake) as log:
    checks = load_checks(snakemake.input.checks)
    not_applicable = not_applicable_reasons(
        snakemake.input.checks,
        snakemake.params.configuration,
        snakemake.params.stages,
        root=".",
    )
    frame = evaluate(checks, root=".", not_applicable=not_applicable)
    log.info("\n%s", format_table(frame))
    atomic_write_csv(snakemake.output.table, frame)
