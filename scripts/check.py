"""Snakemake adapter: print the tolerance table and fail when any check fails (n/a rows,
listed with their reason, are not failures)."""

import sys

import pandas as pd

from smpvisco.analysis.checks.tolerances import failed, format_table

frame = pd.read_csv(snakemake.input.table)
table = format_table(frame)
print(table)
with open(snakemake.log[0], "w") as handle:
    handle.write(table + "\n")
failures = failed(frame)
if len(failures):
    sys.exit(
        f"{len(failures)} tolerance check(s) failed ({', '.join(failures['metric'])}): "
        f"see {snakemake.input.table}"
    )
