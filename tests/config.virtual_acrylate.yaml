# Own-data example without the paper: the virtual acrylate specimen (Arrhenius shift,
# data/reference/virtual_acrylate.yaml), relaxation segments in s / % / MPa with the
# temperature in K. Only what a user must say: the data, T_ref, the Poisson's ratios of the
# material and, as it is synthetic, its truth. `base: null`: nothing of config.yaml (the
# paper's Nafion layer) lies underneath; every other value is the schema's generic default
# (shift law by AICc, DMA range from the data, no paper claims, no strip or membrane runs).
# Used as `snakemake -j2 --configfile tests/config.virtual_acrylate.yaml`.
base: null
dataset:
  name: virtual_acrylate
  format: segments
  path: data/raw/virtual_acrylate/relaxation
  temperature_sweep: data/raw/virtual_acrylate/temperature_sweep.csv
mastercurve: {T_ref: 85.0}
prony: {nu_rubbery: 0.49, nu_glassy: 0.35}
evaluation: {truth: data/reference/virtual_acrylate.yaml}
