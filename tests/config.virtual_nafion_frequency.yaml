# Frequency-domain example: isothermal frequency sweeps (E', E'' at 0.1-100 Hz, 5 per
# decade) of the virtual Nafion specimen, written by
# smpvisco.synthetic.virtual.generate_frequency_sweeps from data/reference/virtual_nafion.yaml.
# The same specimen as the default relaxation data, so the two material cards can be compared.
# Used as `snakemake -j2 --configfile tests/config.virtual_nafion_frequency.yaml`.
stages: {strips: false, membrane: false}
dataset:
  name: virtual_nafion_frequency
  format: frequency
  path: data/raw/virtual_nafion_sweeps
  temperature_sweep: data/raw/virtual_nafion/temperature_sweep.csv
mastercurve:
  T_ref: 160.0
  selected_fit: best
prony_least_squares:
  card: true                  # the card by least squares (the staircase is written beside it)
evaluation:
  truth: data/reference/virtual_nafion.yaml
report:
  configuration: virtual_nafion_frequency
