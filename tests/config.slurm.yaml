# The SLURM integration test (tests/test_slurm.py), on top of tests/config.ci.yaml: a small
# replicate set (4 replicates in 2 jobs) and a small temperature-memory map (2 programming
# temperatures x 2 heating rates, bands from 2 replicate cards), no membrane.
stages: {strips: true, membrane: false, uncertainty: true}
uncertainty:
  replicates: 4
  replicates_per_job: 2
  strips:
    replicates: 2
    map:
      programming_C: {start: 100.0, stop: 150.0, step: 50.0}
      heating_rates_C_per_min: [1.0, 2.0]
      replicates: 2
