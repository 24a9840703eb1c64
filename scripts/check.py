"""Snakemake adapter: print the tolerance table and fail when any check fails."""

import sys

import pandas as pd

from smpvisco.analysis.tolerances import format_table

frame = pd.read_csv(snakemake.input.table)
table = format_table(frame)
print(table)
with open(snakemake.log[0], "w") as handle:
    handle.write(table + "\n")
if not frame["pass"].all():
    sys.exit(
        f"{int((~frame['pass']).sum())} tolerance check(s) failed: see {snakemake.input.table}"
    )
