# A second synthetic specimen the pipeline was never tuned on (data/reference/virtual_wlf.yaml):
# WLF-shaped shift, T_ref = 117.5 degC off the 5-degC grid, another spectrum, CSVs in
# min / fraction / Pa. Used as `snakemake -j2 --configfile tests/config.virtual_wlf.yaml`.
stages:                       # the strip and membrane protocols are Nafion's experiments
  strips: false
  membrane: false
dataset:
  name: virtual_wlf
  path: data/raw/virtual_wlf/relaxation
  temperature_sweep: data/raw/virtual_wlf/temperature_sweep.csv
mastercurve:
  T_ref: 117.5
  selected_fit: best
spectrum:
  polynomial_order: 7         # kept at the paper's value; its failure here is reported
prony:
  # Defaults (28 terms, the paper's eq. 5 route) refuse this specimen: one global 7th-order
  # polynomial cannot follow its sharp transition between two plateaus, h turns negative and
  # the staircase is refused ("3 negative Prony moduli ... total 176 MPa exceeds 0.05 of
  # E_neq"; tests/test_workflow.py runs that too). The route for such a master curve is
  # documented with `spectrum_route` (smpvisco.identification.staircase.build_series: the NNLS
  # route has no such limit); the number of terms stays the default.
  spectrum_route: nnls
  nu_rubbery: 0.49            # the specimen's Poisson's ratios (material data, like the
  nu_glassy: 0.33             # paper's 0.5 / 0.35), not a tuning
dma:
  T_min: 80.0                 # inside the measured relaxation range (75-170 degC)
  T_max: 170.0
evaluation:
  truth: data/reference/virtual_wlf.yaml
paper:
  shift_polynomial: null      # the paper's eq. 10 describes Nafion, not this specimen
report:
  configuration: virtual_wlf
