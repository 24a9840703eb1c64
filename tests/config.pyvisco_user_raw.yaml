# pyvisco's user CSV of the same sweeps (tests/data/pyvisco/freq_user_raw.csv) as exported:
# UTF-8 with a BOM, names row `f,E_stor,E_loss,T,Set`, units row `Hz, MPa, MPa, C, -`, the
# sweeps grouped by `Set`. The identification only (tests/test_pyvisco_layouts.py).
base: null
stages: {strips: false, membrane: false, uncertainty: false}
dataset:
  name: pyvisco_user_raw
  format: frequency
  path: tests/data/pyvisco/freq_user_raw.csv
mastercurve:
  T_ref: -5.0
evaluation:
  # pyvisco's own shift factors of these sweeps (at -5 degC): `snakemake coverage_real`
  independent_shift_factors: tests/data/pyvisco/freq_user_master__shift_factors.csv
