# pyvisco 2.1.3's Eplexor example (tests/data/pyvisco/freq_Eplexor_raw.xls, as exported:
# sheet "Exported Data", a units row under the names), identified to a card at -5 degC,
# the reference temperature of pyvisco's own master curves. benchmarks/bench_pyvisco.py.
stages: {strips: false, membrane: false, uncertainty: false}
dataset:
  name: pyvisco_eplexor
  format: frequency
  path: tests/data/pyvisco/freq_Eplexor_raw.xls
  sheet: Exported Data
  temperature_sweep: null
mastercurve:
  T_ref: -5.0
  selected_fit: best
prony_least_squares:
  card: true
