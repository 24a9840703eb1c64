# TRUTH of a second synthetic specimen, "virtual WLF", which the pipeline has never been
# tuned on: WLF-shaped shift with T_ref off the temperature grid, a different grid, a
# different spectrum (one broad main process plus a small narrow one, a clear rubbery
# plateau), another rise/hold time, and CSV columns in min / fraction / Pa to exercise the
# reader's unit handling.
#
# Read ONLY by smpvisco.synthetic.virtual, tests and the report's truth tables. Units: MPa, s, degC.
# The data in data/raw/virtual_wlf/ are SYNTHETIC, not measured.
specimen: virtual_wlf
description: >-
  Synthetic amorphous network with a WLF shift (C1 = 14, C2 = 120 degC about
  T_ref = 117.5 degC, singular at -2.5 degC, far below every visited temperature).

T_ref_C: 117.5

shift:
  kind: wlf                   # log10 a = -C1 (T - T_ref) / (C2 + T - T_ref)
  C1: 14.0
  C2: 120.0
  T_ref: 117.5

E_inf_MPa: 1.5
E_neq_total_MPa: 2100.0
processes:
  # Centred so that the ~14-decade master curve (1e-6.4..1e7.5 s at T_ref) reaches both the
  # glassy and the rubbery plateau, as the paper's method (E_glassy, E_eq from the measured
  # range) requires; an earlier centre at 1e-5 s left half the glass transition unmeasured
  # and the staircase (eq. 9) was rightly refused.
  - name: main                # broad glass transition
    center_log10_tau: -0.5
    width_decades: 1.8
    weight: 0.96
  - name: slow                # small, narrow second process near the rubbery plateau
    center_log10_tau: 4.0
    width_decades: 0.7
    weight: 0.04

nu_r: 0.49
nu_g: 0.33

protocol:
  relaxation:
    length_mm: 20.0
    width_mm: 4.0
    thickness_mm: 0.5         # cross-section 2 mm^2
    # Not below 75 degC: there the WLF shift between 5-degC neighbours (> 1.5 decades)
    # exceeds the usable window of one segment, and the segments would not overlap.
    temperatures: [170, 165, 160, 155, 150, 145, 140, 135, 130, 125, 120, 115, 110,
                   105, 100, 95, 90, 85, 80, 75]
    strain_step_percent: 0.5
    rise_time_s: 2.0
    record_length_s: 1800.0   # 30 min
    sampling:
      - {interval_s: 0.5, until_s: 20.0}
      - {interval_s: 5.0, until_s: 1800.0}
    units: {time: min, temperature: degC, strain: '-', stress: Pa}
  temperature_sweep:
    T_start_C: 30.0
    T_end_C: 170.0
    heating_rate_C_per_min: 2.0
    frequency_Hz: 1.0
    strain_amplitude_percent: 0.2
    sample_interval_s: 15.0   # one sample every 0.5 degC

noise:
  force_sd_N: 2.0e-5
  stress_relative_sd: 0.003
  temperature_sd_C: 0.08
  sweep_modulus_relative_sd: 0.005
  sweep_temperature_sd_C: 0.1

seed: 19550707
