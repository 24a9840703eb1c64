# pyvisco's "time domain" user CSV (tests/data/pyvisco/time_user_raw.csv) as exported: names
# row `t,E_relax,T,Set`, units row `s,MPa,°C,-` under it, 21 isotherms grouped by `Set`.
# Its values are the frequency sweeps of freq_user_raw.csv relabelled t = 1/f, E = E' (see
# the README there), not a relaxation test. The identification only
# (tests/test_pyvisco_layouts.py).
base: null
stages: {strips: false, membrane: false, uncertainty: false}
dataset:
  name: pyvisco_time_user_raw
  format: long
  path: tests/data/pyvisco/time_user_raw.csv
  long_columns: {time: t, modulus: E_relax, temperature: T, segment: Set}
mastercurve:
  T_ref: -5.0
