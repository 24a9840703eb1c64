# pyvisco's Netzsch Eplexor export (tests/data/pyvisco/freq_Eplexor_raw.xls) as exported:
# 21 frequency sweeps in the sheet "Exported Data", a row of units under the names. The
# identification only (tests/test_pyvisco_layouts.py: `snakemake results/prony/metrics.json`).
base: null
stages: {strips: false, membrane: false, uncertainty: false}
dataset:
  name: pyvisco_eplexor
  format: frequency
  path: tests/data/pyvisco/freq_Eplexor_raw.xls
  sheet: Exported Data
mastercurve:
  T_ref: -5.0
evaluation:
  # pyvisco 2.1.3's own shift factors of these sweeps (master.get_aT, at -5 degC), the
  # z-scores of `snakemake coverage_real`. Not freq_user_master__shift_factors.csv: that
  # master curve is not made of these sweeps (tests/data/pyvisco/README.md)
  independent_shift_factors: tests/data/pyvisco/freq_Eplexor_raw__pyvisco_get_aT.csv
