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
  # pyvisco 2.1.3's own shift factors of these sweeps (master.get_aT, at -5 degC), the
  # z-scores of `snakemake coverage_real`. Not freq_user_master__shift_factors.csv: that
  # master curve is not made of these sweeps (tests/data/pyvisco/README.md)
  independent_shift_factors: tests/data/pyvisco/freq_Eplexor_raw__pyvisco_get_aT.csv
