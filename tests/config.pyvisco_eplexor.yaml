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
  # pyvisco's own shift factors of these sweeps (at -5 degC): `snakemake coverage_real`
  independent_shift_factors: tests/data/pyvisco/freq_user_master__shift_factors.csv
