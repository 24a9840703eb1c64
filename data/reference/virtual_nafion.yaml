# TRUTH of the synthetic "virtual Nafion" specimen (docs/virtual-specimens.md).
#
# Read ONLY by smpvisco.synthetic.virtual (the generator of data/raw/virtual_nafion/), by tests and by
# the report's "recovered vs truth" tables. No analysis step may read this file.
# Units: MPa, s, degC. The data in data/raw/virtual_nafion/ are SYNTHETIC, not measured.
specimen: virtual_nafion
description: >-
  Virtual Nafion: every number is either a value Xiao, Guo & Nguyen (RSC Adv. 2015) report
  or was chosen so that the features they report appear.

T_ref_C: 160.0

# Paper eq. 10, T in degC, used exactly as written: log10 a(160) = -0.09184, not 0.
shift:
  kind: polynomial
  coefficients: [2.76e-6, -4.78e-4, -0.171, 28.2]   # highest power first

# E(t) at T_ref = E_inf + integral h10(s) exp(-t / 10^s) ds,  s = log10 tau,
# h10(s) = E_neq_total * sum_k weight_k * N(s; center_k, width_k)   (per decade of tau)
E_inf_MPa: 0.20
E_neq_total_MPa: 669.96      # = 3 kappa (1 - 2 nu_g) with kappa = 744.4 MPa, nu_g = 0.35
processes:
  - name: alpha               # glass transition
    center_log10_tau: -12.0
    width_decades: 3.5        # standard deviation of the normal density in log10 tau
    weight: 0.90
  - name: cluster             # cluster / flow process
    center_log10_tau: -2.0
    width_decades: 2.5
    weight: 0.10

# Poisson's ratios for the Prony card (paper Sec. 3.2)
nu_r: 0.5
nu_g: 0.35

protocol:
  relaxation:                 # paper Sec. 2.1.1
    length_mm: 15.0
    width_mm: 5.0
    thickness_mm: 0.25        # cross-section 1.25 mm^2
    temperatures: [190, 184, 178, 172, 166, 160, 154, 148, 142, 136, 130, 124, 118,
                   112, 106, 100, 94, 88, 82, 76, 70, 64, 58, 52, 46, 40]
    strain_step_percent: 0.4
    rise_time_s: 1.0          # linear strain rise from t = 0 to t = rise_time
    record_length_s: 1200.0   # 20 min hold; last sample at t = 1200 s
    sampling:                 # first sample one interval after t = 0
      - {interval_s: 0.2, until_s: 10.0}
      - {interval_s: 2.0, until_s: 1200.0}
    units: {time: s, temperature: degC, strain: '%', stress: MPa}
  temperature_sweep:          # paper Sec. 2.1.2
    T_start_C: 20.0
    T_end_C: 180.0
    heating_rate_C_per_min: 1.0
    frequency_Hz: 1.0
    strain_amplitude_percent: 0.4
    sample_interval_s: 30.0   # one sample every 0.5 degC; moduli quasi-static in T

noise:
  force_sd_N: 1.0e-5          # Q800 force resolution, divided by the cross-section
  stress_relative_sd: 0.002   # multiplicative stress noise
  temperature_sd_C: 0.05      # temperature read-out around the set point
  sweep_modulus_relative_sd: 0.005   # multiplicative, independently on E' and E''
  sweep_temperature_sd_C: 0.05

# numpy.random.default_rng(seed); draw order documented in smpvisco/synthetic/virtual.py
seed: 20150101
