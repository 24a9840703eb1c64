# TRUTH of the synthetic specimen virtual_nafion_paper_dma (docs/virtual-specimens.md).
# Read ONLY by the generator, tests and the report's truth tables. SYNTHETIC data.
# Spectrum found by python -m smpvisco.synthetic.calibration (least squares on the
# paper's DMA numbers; residual = gap / the claim's reproduced band):
#   G_eq: paper 0.087, measured 0.08739, residual +0.090
#   kappa: paper 744.4, measured 745.2, residual +0.023
#   G_span_decades: paper 3, measured 2.293, residual -1.413
#   tau_span_decades: paper 24, measured 21.65, residual -1.175
#   onset_C: paper 50, measured 55.12, residual +1.024
#   end_C: paper 140, measured 136.3, residual -0.742
specimen: virtual_nafion_paper_dma
description: Virtual Nafion calibrated to the paper's DMA numbers only (claims 1-3 and eq. 10) by smpvisco.synthetic.calibration;
  the strip and membrane claims 4-8 are predictions.
T_ref_C: 160.0
shift:
  kind: polynomial
  coefficients: [2.76e-06, -0.000478, -0.171, 28.2]
E_inf_MPa: 0.121136
E_neq_total_MPa: 682.109
processes:
- {name: alpha, center_log10_tau: -12.1171, width_decades: 3.512, weight: 0.892065}
- {name: cluster, center_log10_tau: 0.1543, width_decades: 1.9346, weight: 0.107935}
nu_r: 0.5
nu_g: 0.35
protocol:
  relaxation:
    length_mm: 15.0
    width_mm: 5.0
    thickness_mm: 0.25
    temperatures: [190, 184, 178, 172, 166, 160, 154, 148, 142, 136, 130, 124, 118, 112, 106, 100, 94,
      88, 82, 76, 70, 64, 58, 52, 46, 40]
    strain_step_percent: 0.4
    rise_time_s: 1.0
    record_length_s: 1200.0
    sampling:
    - {interval_s: 0.2, until_s: 10.0}
    - {interval_s: 2.0, until_s: 1200.0}
    units: {time: s, temperature: degC, strain: '%', stress: MPa}
  temperature_sweep: {T_start_C: 20.0, T_end_C: 180.0, heating_rate_C_per_min: 1.0, frequency_Hz: 1.0,
    strain_amplitude_percent: 0.4, sample_interval_s: 30.0}
noise: {force_sd_N: 1.0e-05, stress_relative_sd: 0.002, temperature_sd_C: 0.05, sweep_modulus_relative_sd: 0.005,
  sweep_temperature_sd_C: 0.05}
seed: 20150101
