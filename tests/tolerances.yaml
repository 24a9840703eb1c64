# Checked metrics of the workflow's artifacts (evaluated by `snakemake -j2 check`).
#
# kind: correctness  -> against an analytic answer or the virtual specimen's truth
#       stability    -> against a value recorded from an earlier run (regression guard)
#       target       -> a behaviour the project requires of its own numerics (a bound chosen
#                       for a stated reason, not derived from an answer or a recording)
# The paper's claims are NOT here: they get a verdict in the report, where an honest
# "not reproduced" is a result and not a CI failure.
# mode: abs |value - target| <= tolerance; rel |value - target| <= tolerance |target|;
#       max value <= target; min value >= target.
# configurations: which configurations (report.configuration) a check applies to
#       (all when absent).
# stage: strips | membrane for checks of a stage config.yaml can switch off (stages:).
# not_applicable_when: {file, key, equals, reason}: the check is listed as not applicable,
#       with the reason, when that artifact value equals `equals` (or is one of them, for a
#       list; absent: it applies).

checks:
  # --- master curve and shift factors (truth: the specimen's shift function) -------------
  - name: shift_max_relative_error_vs_truth
    file: results/evaluation/identification_vs_truth.json
    key: shift.max_abs_relative
    kind: correctness
    source: truth
    target: 0.05
    tolerance: 0
    mode: max
    why: >-
      With the T_ref offset removed only shifting error remains; the reported 1-sigma
      uncertainty is at most ~0.02 decades at the coldest segment, so 0.05 is 2.5 sigma there
      and many sigma elsewhere. The error with the offset kept (shift.max_abs_absolute, 0.094
      on the default data, 0.092 of it the truth's log10 a(T_ref) under eq. 10) is shown in
      the report as information, not gated: a band wide enough for the offset (0.3) would let
      0.2 decades of real shifting error pass.
  - name: shift_uncertainty_calibration
    file: results/evaluation/identification_vs_truth.json
    key: shift.z_rms
    kind: correctness
    source: truth
    target: 1.25
    tolerance: 0.75
    mode: abs
    why: >-
      RMS of (error / reported sigma) should be ~1 if the uncertainty is honest; with ~25
      segments the sampling spread of an RMS is ~15 %, so the band 0.5..2 (target 1.25 +/-
      0.75) flags a reported sigma that is off by more than a factor of two either way
      (z_rms < 0.5: sigma overestimated, > 2: underestimated).

  # --- spectrum -----------------------------------------------------------------------------
  - name: spectrum_nnls_H_vs_truth
    file: results/evaluation/identification_vs_truth.json
    key: spectrum.nnls.max_abs_log10H
    kind: correctness
    source: truth (cumulative spectrum H)
    target: 0.05
    tolerance: 0
    mode: max
    why: >-
      The regularised NNLS route fits E(t) to ~1e-3 in log10 E; its cumulative H is an
      integral of h and is smooth; 0.05 decades (12 %) leaves room for regularisation bias
      in the interior, one decade away from the ends of the data.
  - name: spectrum_schwarzl_staverman_H_vs_truth
    file: results/evaluation/identification_vs_truth.json
    key: spectrum.ss_paper.max_abs_log10H
    kind: correctness
    source: truth (cumulative spectrum H)
    target: 0.1
    tolerance: 0
    mode: max
    why: >-
      Eq. 5 is a second-approximation inverse: it returns h smeared by a Gamma(2) kernel
      (0.117-decade shift of features). For the truth spectrum's widths this bias is a few
      hundredths of a decade in H; 0.1 allows for it plus the 7th-order polynomial's error.
      On virtual_wlf one global polynomial cannot follow the two plateaus (0.33 decades),
      nor on the virtual WLF master curve (0.28) or the virtual acrylate (0.21): a finding
      about the paper's route, reported in identification_vs_truth.json and the report.
      It gates the card only where the card is built on it.
    not_applicable_when:
      file: results/prony/metrics.json
      key: card_spectrum
      equals: [nnls, none]
      reason: >-
        the card's moduli do not come from the eq. 5 spectrum (a staircase on the NNLS
        spectrum, or the least-squares card); its error is reported, not a gate of this run

  # --- Prony series -------------------------------------------------------------------------
  - name: prony_rms_log10E_vs_master_curve
    file: results/prony/metrics.json
    key: prony_rms_log10E
    kind: correctness
    source: the master curve the series was built from
    target: 0.02
    tolerance: 0
    mode: max
    why: Issue 2 acceptance; one term per decade should reproduce E(t) to a few percent.
  - name: prony_rms_log10E_vs_truth
    file: results/evaluation/identification_vs_truth.json
    key: modulus.prony_rms_log10E
    kind: correctness
    source: truth E(t) at T_ref
    target: 0.02
    tolerance: 0
    mode: max
    why: Same bound as against the master curve; the master curve itself is within ~0.005.
  - name: kappa_vs_truth
    file: results/evaluation/identification_vs_truth.json
    key: modulus.kappa_rel
    kind: correctness
    source: truth kappa = E_neq/(3(1-2 nu_g))
    target: 0.0
    tolerance: 0.02
    mode: abs
    why: >-
      Issue 2 acceptance (2 %). The paper's rule uses the largest measured modulus, which
      lies ~1 % below the true glassy modulus for this truth.
  - name: E_eq_vs_truth_at_longest_time
    file: results/evaluation/identification_vs_truth.json
    key: modulus.E_eq_rel_to_E_at_t_max
    kind: correctness
    source: truth E(t_max) at T_ref
    target: 0.0
    tolerance: 0.05
    mode: abs
    why: >-
      The paper's rule E_eq = smallest measured modulus estimates E at the longest reduced
      time; 5 % is the issue's G_eq acceptance band (G_eq = E_eq / 3).
    not_applicable_when:
      file: results/segments/metrics.json
      key: domain
      equals: frequency
      reason: >-
        a frequency sweep measures no E(t) to take the smallest value of: the card's E_eq is
        fitted to E' and E'' (the long-time limit of the series), not set by this rule

  # --- DMA sweep ----------------------------------------------------------------------------
  - name: storage_modulus_vs_measured_sweep
    file: results/dma_sweep/metrics.json
    key: versus_measured.storage_max_rel_error
    kind: correctness
    source: virtual measured sweep (truth spectrum + noise)
    target: 0.10
    tolerance: 0
    mode: max
    why: Issue 2 acceptance, E' within 10 % over 40-172 degC.
  - name: tan_delta_peak_vs_measured_sweep
    file: results/dma_sweep/metrics.json
    key: versus_measured.tan_delta_peak_difference_C
    kind: correctness
    source: virtual measured sweep
    target: 0.0
    tolerance: 5.0
    mode: abs
    why: >-
      Issue 2 acceptance (5 degC), on the cell-averaged eq. 11 (dma.cell_average); the raw
      discrete sweep ripples with the tau spacing and its maximum is reported separately.
      Not applicable when the specimen's noise-free tan d has no peak inside the sweep range
      (virtual_wlf: it rises monotonically to 170 degC, with a shoulder near 150 degC on
      which the noisy measured sweep has a local maximum, 147.5 degC, that is no peak).
    not_applicable_when:
      file: results/evaluation/identification_vs_truth.json
      key: sweep_cell_averaged.truth_tan_delta_peak_at_sweep_edge
      equals: true
      reason: >-
        the truth's tan d has no peak inside the sweep range (its maximum is at an edge), so
        there is no peak temperature to compare

  # --- stability: values recorded from the run of 2026-12-13 on the default configuration --
  - name: stability_G_eq
    file: results/prony/metrics.json
    key: G_eq
    kind: stability
    source: baseline run (default configuration)
    target: 0.0875714
    tolerance: 0.002
    mode: rel
    why: Deterministic pipeline on committed data; 0.2 % allows BLAS/platform differences only.
    configurations: [default, ci]
  - name: stability_kappa
    file: results/prony/metrics.json
    key: kappa
    kind: stability
    source: baseline run (default configuration)
    target: 734.9087
    tolerance: 0.002
    mode: rel
    why: Deterministic pipeline on committed data; 0.2 % allows platform differences only.
    configurations: [default, ci]
  - name: stability_tan_delta_peak
    file: results/dma_sweep/metrics.json
    key: transition.tan_delta_peak_C
    kind: stability
    source: baseline run (default configuration)
    target: 107.03
    tolerance: 0.2
    mode: abs
    why: Deterministic; 0.2 degC is below the 0.5 degC sweep grid.
    configurations: [default, ci]

  # --- strip simulations -------------------------------------------------------------------
  - name: recovery_time_step_convergence
    stage: strips
    file: results/recovery/metrics.json
    key: model_convergence_max_abs_strain_difference
    kind: correctness
    source: independent run with halved time steps
    target: 0.003
    tolerance: 0
    mode: max
    why: >-
      The exponential-map update is first order in time for these ramps: halving the steps
      changes the strain histories by ~7e-4 (CI steps are twice as coarse: ~1.4e-3). 3e-3 is
      well below the model-vs-truth gap (~1e-2), so the answer does not depend on the steps.
  - name: recovery_model_vs_truth_gap
    stage: strips
    file: results/recovery/metrics.json
    key: gap_max_abs_strain_difference
    kind: correctness
    source: truth (virtual experiments on a 240-branch discretisation of the truth spectrum)
    target: 0.03
    tolerance: 0
    mode: max
    why: >-
      The identified N-term model differs from the truth by identification error (shift and
      spectrum); the N study shows the gap levels off at ~0.01 strain from N ~ 20. Three
      times that floor flags a broken identification or integration.
  - name: recovery_activation_order
    stage: strips
    file: results/recovery/metrics.json
    key: virtual_activation_increases
    kind: correctness
    source: truth material (virtual experiments)
    target: 1
    tolerance: 0
    mode: min
    why: >-
      On the truth material the temperature memory effect must appear (10 % recovery at
      ~56, 74, 116 degC for Td = 85, 120, 155); this guards the simulation machinery, the
      paper's claim itself is judged in the report.

  # --- FE membrane ------------------------------------------------------------------------
  - name: membrane_buckled_after_first_compression
    stage: membrane
    file: results/membrane/metrics.json
    key: pattern.compress_160.alternating
    kind: correctness
    source: mechanics (periodic cell beyond its bifurcation)
    target: 1
    tolerance: 0
    mode: min
    why: >-
      At -25 % the symmetric branch is unstable (it loses stability near -5 %); the holes
      must be alternating ellipses (neighbours perpendicular), not a symmetric shrink.
  - name: membrane_buckled_after_third_programming_step
    stage: membrane
    file: results/membrane/metrics.json
    key: pattern.compress_80.alternating
    kind: correctness
    source: mechanics
    target: 1
    tolerance: 0
    mode: min
    why: The -20 % compression at 80 degC must give the alternating pattern again (paper Fig. 8).
  - name: membrane_hole_area_after_first_compression
    stage: membrane
    file: results/membrane/metrics.json
    key: pattern.compress_160.area_ratio_mean
    kind: correctness
    source: analytic (incompressible matrix, prismatic holes, in-plane periodicity fixed)
    target: 0.670
    tolerance: 0.03
    mode: abs
    why: >-
      The cell keeps its in-plane size and loses 25 % of its height; an incompressible matrix
      keeps its volume, so the holes take the whole loss: area ratio = (1 - 0.25/phi) / 0.75
      = 0.670 for porosity phi = pi 0.4^2 = 0.503. 0.03 covers the slight compressibility
      (kappa/G ~ 1e4) and the non-prismatic bulging of the hole walls.
  - name: membrane_mean_newton_iterations
    stage: membrane
    file: results/membrane/metrics.json
    key: mean_newton_iterations
    kind: target
    source: project target (Newton with the consistent tangent)
    target: 5.0
    tolerance: 0
    mode: max
    why: >-
      With the consistent tangent Newton converges quadratically, so a step started from the
      converged previous one needs 2-4 iterations to the residual tolerance; a mean above 5
      per step means the tangent or the step control is wrong (an inconsistent tangent
      converges linearly and needs tens).
  - name: membrane_recovers_to_round_holes
    stage: membrane
    file: results/membrane/metrics.json
    key: recovery.aspect_end
    kind: target
    source: project target (full recovery at 170 degC, paper Fig. 8)
    target: 1.15
    tolerance: 0
    mode: max
    why: >-
      At 170 degC the programmed strains have relaxed and the holes must be close to circles
      again (aspect 1). The 0.14 % imperfection and the slowest branches, not fully relaxed
      after the heating, leave a few percent (CI mesh: 1.079); 1.15 allows for those and
      flags a hole that stays visibly elliptic (after the release the programmed ellipses
      have aspect ~3).
