# TRUTH of a third synthetic specimen, "virtual acrylate": a material the paper says nothing
# about, for the own-data example tests/config.virtual_acrylate.yaml (no paper layer, no
# paper claims). Arrhenius shift (Ea = 250 kJ/mol about T_ref = 85 degC), temperatures
# 40-130 degC in 5 degC steps, a spectrum of one broad process, CSV columns in s / % / MPa
# with the temperature in kelvin.
#
# Read ONLY by smpvisco.synthetic.virtual, tests and the report's truth tables. Units: MPa, s, degC.
# The data in data/raw/virtual_acrylate/ are SYNTHETIC, not measured.
specimen: virtual_acrylate
description: >-
  Synthetic acrylate-like network with an Arrhenius shift (Ea = 250 kJ/mol about
  T_ref = 85 degC), a glassy modulus near 2.5 GPa and a rubbery plateau of 2 MPa.

T_ref_C: 85.0

shift:
  kind: arrhenius             # log10 a = Ea / (R ln 10) (1/T - 1/T_ref), T in K
  Ea: 250000.0                # J/mol
  T_ref: 85.0

E_inf_MPa: 2.0
E_neq_total_MPa: 2500.0
processes:
  # Centred in the ~11-decade master curve (1e-3.9..1e7.3 s at T_ref), narrow enough that
  # both plateaus are reached inside it (E_glassy, E_eq from the measured range).
  - name: main
    center_log10_tau: 1.5
    width_decades: 1.1
    weight: 1.0

nu_r: 0.49
nu_g: 0.35

protocol:
  relaxation:
    length_mm: 20.0
    width_mm: 5.0
    thickness_mm: 0.5         # cross-section 2.5 mm^2
    temperatures: [130, 125, 120, 115, 110, 105, 100, 95, 90, 85, 80, 75, 70, 65, 60, 55,
                   50, 45, 40]
    strain_step_percent: 0.3
    rise_time_s: 1.0
    record_length_s: 1800.0   # 30 min
    sampling:
      - {interval_s: 0.2, until_s: 10.0}
      - {interval_s: 2.0, until_s: 120.0}
      - {interval_s: 10.0, until_s: 1800.0}
    units: {time: s, temperature: K, strain: '%', stress: MPa}
  temperature_sweep:
    T_start_C: 30.0
    T_end_C: 140.0
    heating_rate_C_per_min: 2.0
    frequency_Hz: 1.0
    strain_amplitude_percent: 0.1
    sample_interval_s: 15.0   # one sample every 0.5 degC

noise:
  force_sd_N: 2.0e-5
  stress_relative_sd: 0.003
  temperature_sd_C: 0.08
  sweep_modulus_relative_sd: 0.005
  sweep_temperature_sd_C: 0.1

seed: 20261216
