# Found by a bare `snakemake` (Snakemake looks for profiles/default next to the Snakefile
# or in the working directory), so `make reproduce` and `snakemake -j2` behave the same.
cores: 2
printshellcmds: true
# After a killed run: rerun the jobs it left incomplete instead of stopping.
rerun-incomplete: true
