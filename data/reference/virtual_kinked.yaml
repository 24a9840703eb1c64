# TRUTH of a synthetic specimen whose shift law has a kink at T_g, "virtual kinked": the
# acrylate-like network of virtual_acrylate.yaml with a piecewise shift, Arrhenius below
# T_g = 85 degC and WLF above, continuous at T_g with a slope three times steeper above it
# (a thermoset's factors across its glass transition). No polynomial, WLF or Arrhenius law
# follows it; the leave-one-isotherm-out model-form error of those laws measures by how much
# (smpvisco.identification.shift.law_crossval; tests/test_law_crossval.py).
#
# Read ONLY by smpvisco.synthetic.virtual and tests. Units: MPa, s, degC. No raw data are
# shipped for it: the tests generate them.
specimen: virtual_kinked
description: >-
  Synthetic acrylate-like network with a kinked shift (Arrhenius, Ea = 200 kJ/mol, below
  T_g = 85 degC; WLF, C1 = 12, C2 = 50 K, above), a glassy modulus near 2.5 GPa and a
  rubbery plateau of 2 MPa.

T_ref_C: 85.0

shift:
  kind: piecewise             # Arrhenius below T_g, WLF above, continuous, 0 at T_ref
  T_g: 85.0
  Ea: 200000.0                # J/mol below T_g: slope -0.08 / K at T_g
  C1: 12.0                    # above T_g: slope -C1 / C2 = -0.24 / K at T_g, three times steeper
  C2: 50.0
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
