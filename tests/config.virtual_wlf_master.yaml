# Master-curve example: an already shifted master curve of the virtual WLF specimen at
# T_ref = 117.5 degC (time in min, modulus in Pa, as "Time (min)", "E(t) (Pa)") with the
# shift factors it was built with, written by smpvisco.synthetic.virtual.generate_master_curve
# from data/reference/virtual_wlf.yaml. Shifting is skipped; the shift functions are fitted to
# the given factors (WLF chosen by AIC). No paper claims apply to this material.
# Used as `snakemake -j2 --configfile tests/config.virtual_wlf_master.yaml`.
stages: {strips: false, membrane: false}
dataset:
  name: virtual_wlf_master
  format: master_curve
  path: data/raw/virtual_wlf_master/master_curve.csv
  shift_factors: data/raw/virtual_wlf_master/shift_factors.csv
  temperature_sweep: data/raw/virtual_wlf/temperature_sweep.csv
mastercurve:
  T_ref: 117.5
  selected_fit: best
prony:
  spectrum_route: nnls        # as tests/config.virtual_wlf.yaml: the polynomial route fails here
  n_terms: 42
  nu_rubbery: 0.49
  nu_glassy: 0.33
prony_least_squares:
  card: true
dma:
  T_min: 80.0
  T_max: 170.0
evaluation:
  truth: data/reference/virtual_wlf.yaml
paper:
  shift_polynomial: null
report:
  configuration: virtual_wlf_master
