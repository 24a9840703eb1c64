# TRUTH of a thermorheologically complex synthetic specimen, "virtual complex": the network
# of virtual_kinked.yaml (glassy modulus near 2.5 GPa, rubbery plateau 2 MPa, T_g = 85 degC)
# whose glass-rubber transition is two processes with shift laws of their own. The
# segmental modes, which carry the drop from the glass, follow the kinked specimen's law
# (Arrhenius, Ea = 200 kJ/mol, below T_g; WLF, C1 = 12, C2 = 50 K, above). The slower chain
# modes, the last 3 % of the drop down to the rubbery plateau, follow a law of the same form
# with a tenth less temperature dependence (Ea = 180 kJ/mol, C1 = 10.8, C2 = 50 K): their
# log10 a(T) is 0.9 times the segmental one. No single a(T) superposes the isotherms across
# the transition (docs/uncertainty.md, "thermorheologically complex").
#
# Read ONLY by smpvisco.synthetic.virtual and tests. Units: MPa, s, degC. No raw data are
# shipped for it: the tests generate them.
specimen: virtual_complex
description: >-
  Synthetic acrylate-like network, thermorheologically complex: segmental modes (97 % of
  the glass-rubber drop) with Arrhenius Ea = 200 kJ/mol below T_g = 85 degC and WLF C1 = 12,
  C2 = 50 K above; chain modes (3 %) with Ea = 180 kJ/mol and C1 = 10.8, C2 = 50 K.

T_ref_C: 85.0

# no specimen-wide shift: each process names its own (a thermorheologically complex truth)
E_inf_MPa: 2.0
E_neq_total_MPa: 2500.0
processes:
  # Two overlapping processes inside the ~11-decade master curve: the segmental modes at
  # 10 s at T_ref, the chain modes two decades slower (E(t) from about 75 MPa to the
  # plateau); both plateaus are reached inside the measured range.
  - name: segmental
    center_log10_tau: 1.0
    width_decades: 1.0
    weight: 0.97
    shift:
      kind: piecewise         # Arrhenius below T_g, WLF above, continuous, 0 at T_ref
      T_g: 85.0
      Ea: 200000.0            # J/mol: slope -0.08 / K at T_g from below
      C1: 12.0                # slope -C1 / C2 = -0.24 / K at T_g from above
      C2: 50.0
      T_ref: 85.0
  - name: chain
    center_log10_tau: 3.0
    width_decades: 1.0
    weight: 0.03
    shift:
      kind: piecewise         # 0.9 times the segmental log10 a(T) at every temperature
      T_g: 85.0
      Ea: 180000.0
      C1: 10.8
      C2: 50.0
      T_ref: 85.0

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

seed: 20261222
