# Cluster profile (SLURM): `snakemake --workflow-profile workflow/profiles/slurm`.
# Needs the executor plugin, pinned in requirements.txt.
# To run on your own cluster, set what your site requires below (partition, account,
# QOS) and the runtime (minutes) and memory (MB) per rule; every rule not named under
# set-resources gets default-resources. tests/test_slurm.py runs this profile on the
# single-node cluster of workflow/cluster/local-slurm.sh.
executor: slurm
jobs: 50
latency-wait: 60
rerun-incomplete: true
show-failed-logs: true
default-resources:
  runtime: 30                 # minutes
  mem_mb: 2000
  cpus_per_task: 1
  # slurm_partition: compute  # your partition (default: the cluster's default)
  # slurm_account: my_group   # your account (default: guessed from sacctmgr)
set-resources:
  simulate_membrane:
    runtime: 60
    mem_mb: 4000
  bootstrap_identification:   # one batch of replicates of the identification chain
    runtime: 10
    mem_mb: 1000
  coverage_realisation:       # one noise realisation with its own bootstrap
    runtime: 30
    mem_mb: 1000
