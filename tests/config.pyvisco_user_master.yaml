# pyvisco's master curve at -5 degC with the shift factors it was built with
# (tests/data/pyvisco/freq_user_master.csv, freq_user_master__shift_factors.csv) as exported:
# names row and units row in each, a BOM in the shift factors. The identification only
# (tests/test_pyvisco_layouts.py).
base: null
stages: {strips: false, membrane: false, uncertainty: false}
dataset:
  name: pyvisco_user_master
  format: master_curve
  path: tests/data/pyvisco/freq_user_master.csv
  shift_factors: tests/data/pyvisco/freq_user_master__shift_factors.csv
mastercurve:
  T_ref: -5.0
