# Science parameters of the reproduction of Xiao, Guo & Nguyen (2015): the paper's values
# (`paper:`), its cubic shift, its 40-172 degC sweep and its strip and membrane protocols, set
# on top of the schema's generic defaults. A config given with `--configfile` is merged over
# this file unless it says `base: null` (docs/usage.md, "Your own data"). Every key with its
# type, default and meaning: docs/configuration.md. Cores and executor settings live in the
# profiles, not here. The defaults of the sections the package reads itself (protocols,
# recovery.step_control, membrane) live in src/smpvisco/core/schemas/ and are not repeated.

# --- Input data --------------------------------------------------------------------------
# The shipped data are SYNTHETIC (a virtual Nafion specimen, see data/README.md). For your
# own DMA exports see docs/usage.md: `path` is a folder or a file, relative to the project.
dataset:
  name: virtual_nafion
  format: segments            # segments | long | frequency | master_curve
  path: data/raw/virtual_nafion/relaxation
  pattern: "*.csv"            # files read from the path folder
  long_columns:               # only for format: long
    time: time
    modulus: modulus
    temperature: temperature
    segment: segment
  temperature_sweep: data/raw/virtual_nafion/temperature_sweep.csv   # measured sweep for Fig. 3 (null: none)

# --- Optional stages (the identification chain, Figs. 1-3, always runs) -------------------
# The strip protocols and the membrane are the paper's Nafion experiments; switch them off
# for a material they do not fit, or write protocols for it below.
stages:
  strips: true                # Figs. 4-6: temperature memory, multi-stage, dual programming (default off)
  membrane: true              # Figs. 7-8: the finite-element membrane (default off)
  uncertainty: true           # bootstrap bands on the identification (results/uncertainty)

# --- Uncertainty: parametric bootstrap from each file's measured noise -------------------
uncertainty:
  replicates: 50              # R: each replicate runs the whole identification chain
  replicates_per_job: 10      # replicates per job (the unit a cluster run fans out)
  seed: 20261215              # replicate r draws from default_rng([seed, r])
  levels: [0.9, 0.95]         # central probability of each band
  refined_terms_factor: 4     # terms of the refined reference card per term of the card
  strips:                     # bands on Figs. 4-6 (the strip protocols on replicate cards)
    replicates: 20            # replicate cards that run the strip protocols
    map:                      # `snakemake tm_map`: T at 10/50/90 % recovery over a grid
      programming_C: {start: 60.0, stop: 170.0, step: 5.0}   # degC
      heating_rates_C_per_min: [0.5, 1.0, 2.0, 5.0]        # degC/min
      rate_segment: recover   # the heating segment of the temperature-memory template
      replicates: 10          # replicate cards behind the map's bands
      levels: [0.9]           # central probability of the map's bands
  coverage:                   # `snakemake coverage`: bands vs truth on new noise seeds
    realisations: 50          # K noise realisations (K = 20 fails a calibrated 90 % band 1 time in 6)
    replicates: 30            # R per realisation
    seed: 1000                # realisation k draws its raw-data noise with seed + k
    bootstrap_seed: 7         # realisation k's replicate r draws from default_rng([bootstrap_seed + k, r])
    strip_replicates: 10      # of them, run through the temperature-memory protocols (T10)
    truths: fixed             # fixed: every realisation the shipped truth (new noise) | ensemble: its own truth
    # ensemble only: realisation k's truth drawn around the shipped one from
    # default_rng([seed, k]) (smpvisco.synthetic.truth_ensemble.perturbed_truth). Why these spreads
    # keep every member a Nafion-like specimen of this protocol: docs/uncertainty.md.
    truth_perturbation:
      seed: 2015
      centre_sd_decades: 0.5    # SD of each process centre's shift (decades of tau)
      width_log_sd: 0.1         # process widths scaled by exp(N(0, s))
      weight_log_sd: 0.2        # process weights scaled by exp(N(0, s)), then renormalised
      E_inf_log_sd: 0.1         # rubbery modulus E_inf scaled by exp(N(0, s))
      shift_relative_sd: 0.05   # log10 a(T) - log10 a(T_ref) scaled by 1 + N(0, s)

# --- Ingest: validation, trimming, resampling --------------------------------------------
ingest:
  trim_rise_times: 10         # drop t < trim_rise_times * rise time (strain-rise transient)
  min_time_s: 0.0             # s; extra lower cut (a long table has no rise-time information)
  points_per_decade: 20       # log-uniform resampling density
  min_points: 10              # fewer points after trimming is an error
  temperature_tolerance_C: 1.0  # degC; a reading farther from its segment's median is an error

# --- Time-temperature superposition -----------------------------------------------------
mastercurve:
  T_ref: 160.0                # degC, paper Sec. 2.1.1
  refine: true                # global refinement after neighbour-pair shifts
  polynomial_order: 3         # eq. 10 form: cubic in T
  selected_fit: polynomial    # paper: eq. 10 (default best: polynomial | wlf | arrhenius by AICc)

# --- Continuous spectrum (eqs. 4-6) ------------------------------------------------------
spectrum:
  polynomial_order: 7         # paper: 7th-order fit of log E vs log t
  grid_points_per_decade: 50  # points per decade of tau at which h and H are evaluated
  ss_method: paper            # paper: eq. 5 as printed | moment_matched: third-order variant
  nnls_points_per_decade: 4   # independent cross-check route (regularised NNLS)
  nnls_rule: gcv              # regularisation parameter by generalised cross-validation

# --- Discrete Prony series (eqs. 7-9) ---------------------------------------------------
prony:
  n_terms: 28                 # about one term per decade of the master curve
  spectrum_route: schwarzl_staverman  # H for the staircase: schwarzl_staverman (paper) | nnls
  E_eq_rule: min_measured     # paper: smallest measured relaxation modulus
  E_glassy_rule: max_measured # paper: E_neq = E_glassy - E_eq from the measured range
  nu_rubbery: 0.5             # Poisson's ratio of the equilibrium branch (paper)
  nu_glassy: 0.35             # Poisson's ratio of the non-equilibrium branches (paper)
  margin_decades: 0.0         # decades by which [tau_min, tau_max] extends beyond t/2 of the data
  on_negative: merge          # negative staircase terms: merge into neighbour | raise | keep
  negative_tolerance: 0.05    # refuse when negative terms exceed this fraction of E_neq

# --- Prony series by least squares (beside the staircase; docs/method.md) ---------------
# Non-negative moduli fitted to log10 E of the master curve on the same tau grid; both
# routes' RMS log10 E against N is written to results/prony/rms_vs_n.csv.
prony_least_squares:
  card: false                 # paper: the staircase is the card (default true: this route)
  n_terms: auto               # an integer, or auto: smallest N meeting the criterion below
  refine_tau: true            # then free the relaxation times (bounded least squares)
  E_eq: rule                  # rule: prony.E_eq_rule (as the staircase) | fitted
  auto: {criterion: target, target_rms_log10E: 0.004, n_min: 2, max_per_decade: 2.0}

# --- DMA temperature sweep prediction (eq. 11) -----------------------------------------
dma:
  frequency_hz: 1.0           # Hz
  T_min: 40.0                 # paper Fig. 3 (default null: the measured temperatures)
  T_max: 172.0                # degC, paper Fig. 3
  dT: 0.5                     # degC, temperature step of the predicted sweep
  cell_average: true          # transition metrics on eq. 11 averaged over one tau spacing
  transition_fraction: 0.1    # onset/end: tan d above baseline + 10 % of the peak height
  min_prominence: 0.02        # a tan d peak must stand out by 2 % of the tan d range

# --- Evaluation against a known truth (synthetic specimens only; null for real data) ------
# Read only by the evaluation step and the report, never by the analysis.
evaluation:
  truth: data/reference/virtual_nafion.yaml

# --- Values the paper reports (only for comparison in figures and the report) ------------
paper:
  G_eq: 0.087                 # MPa
  kappa: 744.4                # MPa
  shift_polynomial: [2.76e-6, -4.78e-4, -0.171, 28.2]   # eq. 10, T in degC
  transition_span_C: [50.0, 140.0]            # degC, onset and end of the glass transition
  tme_programming_C: [85.0, 120.0, 155.0]     # degC, temperature-memory programming temperatures
  dual_separation_C: 80.0                     # degC, where the dual-programming curves separate
  dual_merge_C: 130.0                         # degC, where they merge
  membrane_sequence_C: [70.0, 85.0, 125.0, 170.0]   # degC, the membrane's recovery sequence

# --- Strip protocols (Sec. 2.2; docs/protocols.md) ---------------------------------------
# A family with `cases` is a template: "{name}" strings take each case's value.
# Segment kinds: hold | strain_ramp | temperature_ramp | release; control: strain | force
# (force = zero axial force; release = force ramped linearly to zero). Strains are
# engineering strains of the strip. `choices` are modelling choices where the paper is silent.
protocols:
  temperature_memory:
    description: "Sec. 2.2.1, Fig. 4: programme at Td, fix at 40 degC, free recovery to 180 degC"
    cases:
      - {name: tme_155, Td: 155.0}
      - {name: tme_120, Td: 120.0}
      - {name: tme_85, Td: 85.0}
    initial_temperature_C: "{Td}"
    segments:
      - {name: equilibrate, kind: hold, control: force, duration_s: 900.0}
      - {name: stretch, kind: strain_ramp, strain_target: 0.5, duration_s: 120.0}
      - {name: cool, kind: temperature_ramp, control: strain, temperature_target_C: 40.0, rate_C_per_min: 3.0}
      - {name: fix, kind: hold, control: strain, duration_s: 300.0}
      - {name: unload, kind: release, duration_s: 60.0}
      - {name: recover, kind: temperature_ramp, control: force, temperature_target_C: 180.0, rate_C_per_min: 1.0}
    choices:
      - "equilibration at Td: 15 min stress-free hold (Sec. 2.2.1); without thermal expansion it changes nothing"
      - "unloading: axial force ramped linearly to zero in 60 s at 40 degC (duration not stated)"
  multi_stage:
    description: "Sec. 2.2.2, Fig. 5: programme 80 % at 155 degC, recover through 20-min holds"
    initial_temperature_C: 155.0
    segments:
      - {name: equilibrate, kind: hold, control: force, duration_s: 900.0}
      - {name: stretch, kind: strain_ramp, strain_target: 0.8, duration_s: 192.0}
      - {name: cool, kind: temperature_ramp, control: strain, temperature_target_C: 40.0, rate_C_per_min: 3.0}
      - {name: fix, kind: hold, control: strain, duration_s: 300.0}
      - {name: unload, kind: release, duration_s: 60.0}
      - {name: hold_40, kind: hold, control: force, duration_s: 1200.0}
      - {name: heat_100, kind: temperature_ramp, control: force, temperature_target_C: 100.0, rate_C_per_min: 3.0}
      - {name: hold_100, kind: hold, control: force, duration_s: 1200.0}
      - {name: heat_120, kind: temperature_ramp, control: force, temperature_target_C: 120.0, rate_C_per_min: 3.0}
      - {name: hold_120, kind: hold, control: force, duration_s: 1200.0}
      - {name: heat_140, kind: temperature_ramp, control: force, temperature_target_C: 140.0, rate_C_per_min: 3.0}
      - {name: hold_140, kind: hold, control: force, duration_s: 1200.0}
      - {name: heat_160, kind: temperature_ramp, control: force, temperature_target_C: 160.0, rate_C_per_min: 3.0}
      - {name: hold_160, kind: hold, control: force, duration_s: 1200.0}
    choices:
      - "equilibration at 155 degC: 15 min stress-free hold, as in Sec. 2.2.1 (not stated for this test)"
      - "stretch: 80 % at the Sec. 2.2.1 strain rate (50 % in 2 min), i.e. in 192 s (rate not stated)"
      - "cooling to 40 degC at 3 degC/min at constant strain, then 5 min isostrain hold (as in Sec. 2.2.1)"
      - "unloading: axial force ramped linearly to zero in 60 s at 40 degC (duration not stated)"
  dual_programming:
    description: "Sec. 2.2.3, Fig. 6: 40 % at T1, cool to T2, another 40 % at T2, fix, free recovery to 170 degC"
    cases:
      - {name: dual_155_120, T1: 155.0, T2: 120.0}
      - {name: dual_155_85, T1: 155.0, T2: 85.0}
      - {name: dual_120_85, T1: 120.0, T2: 85.0}
    initial_temperature_C: "{T1}"
    segments:
      - {name: equilibrate, kind: hold, control: force, duration_s: 900.0}
      - {name: stretch_1, kind: strain_ramp, strain_target: 0.4, duration_s: 96.0}
      - {name: cool_1, kind: temperature_ramp, control: strain, temperature_target_C: "{T2}", rate_C_per_min: 3.0}
      - {name: hold_T2, kind: hold, control: strain, duration_s: 300.0}
      - {name: stretch_2, kind: strain_ramp, strain_target: 0.8, duration_s: 96.0}
      - {name: cool_2, kind: temperature_ramp, control: strain, temperature_target_C: 40.0, rate_C_per_min: 3.0}
      - {name: fix, kind: hold, control: strain, duration_s: 300.0}
      - {name: unload, kind: release, duration_s: 60.0}
      - {name: recover, kind: temperature_ramp, control: force, temperature_target_C: 170.0, rate_C_per_min: 1.0}
    choices:
      - "equilibration at T1: 15 min stress-free hold (Sec. 2.2.3)"
      - "both stretches at the Sec. 2.2.1 strain rate (50 % in 2 min): 40 % in 96 s each (rates not stated)"
      - "5 min isostrain hold at 40 degC before unloading, as in Sec. 2.2.1 (not stated)"
      - "unloading: axial force ramped linearly to zero in 60 s at 40 degC (duration not stated)"

# --- Uniaxial shape-memory simulations: numerics and metrics ----------------------------
recovery:
  # step_control: steps of the strip simulations (smpvisco.mechanics.uniaxial.StepControl).
  #   Defaults: src/smpvisco/core/schemas/step_control.schema.yaml; override keys here.
  convergence_step_factor: 0.5   # each run is repeated with steps times this; the change is reported
  metrics:
    unload_segment: unload       # the strain after this segment is the fixed strain
    recovery_segment: recover    # heating segment compared between protocols
    levels: [0.1, 0.5, 0.9]      # recovery ratios whose temperatures are reported
    rate_smoothing_C: 3.0        # degC, moving-average window of dR/dT
  snapshot_segment: cool         # Fig. 4b: branch stresses at the end of cooling (TME runs)
  dual_threshold_strain: 0.01    # |difference| that counts as "separated" (claim 7)
  dual_measure: strain           # strain | recovered_strain (eps_fixed - eps) | recovery_ratio
  dual_separation: [dual_155_85, dual_120_85]
  dual_merge: [dual_155_120, dual_155_85]
  claims:                        # which protocol cases play which part (claims 4-7, Figs. 4-6)
    temperature_memory_family: temperature_memory   # claims 4, 5 and Fig. 4
    programming_parameter: Td                       # its case parameter: programming temperature
    multi_stage_case: multi_stage                   # claim 6 and Fig. 5
    dual_family: dual_programming                   # Fig. 6
    dual_parameters: [T1, T2]                       # its case parameters: the two temperatures
    dual_reference_case: tme_120  # paper: separation ~ its activation, merge ~ its full recovery
  virtual:                       # virtual experiments: the same protocols on the truth material
    n_branches: 240              # dense Prony discretisation of the truth spectrum (>= 200)
  n_study:                       # identification repeated with N Prony terms (eqs. 8-9)
    n_terms: [5, 10, 20, 40]
    cases: null                  # null: every case of claims.temperature_memory_family

# --- FE membrane with a periodic array of holes (Figs. 7, 8; smpvisco.fe) -----------------
# Geometry (pitch 1, r/p = 0.4, t/p = 0.25, ellipticity 0.0014 of one hole), the default mesh
# (16 x 8 x 4 = 512 hexahedra, one layer), in_plane: fixed, the material pruning, stepping,
# solver, buckling and recovery-metric options have their defaults, with their meaning, in
# src/smpvisco/core/schemas/membrane.schema.yaml (the package uses them without this file).
# Override any key here, e.g. `stepping: {max_strain_increment: 0.005}`.
membrane:
  mesh_ci: {n_theta: 4, n_radial: 2}       # 128 hexahedra (CI)
  mesh_fine: {n_theta: 16, n_radial: 8}    # 2048 hexahedra
  protocol:                   # smpvisco.mechanics.protocols segments; strain = thickness eng. strain
    initial_temperature_C: 160.0
    choices:
      - "release at 40 degC: top-face reactions ramped to zero in 60 s (duration not stated)"
      - "stretch at 120 degC over 100 s like the two compressions (rate not stated)"
      - "recovery: top face traction-free node by node"
    segments:
      - {name: compress_160, kind: strain_ramp, strain_target: -0.25, duration_s: 100.0}
      - {name: cool_120, kind: temperature_ramp, temperature_target_C: 120.0, rate_C_per_min: 6.0, control: strain}
      - {name: stretch_120, kind: strain_ramp, strain_target: 0.25, duration_s: 100.0}
      - {name: cool_80, kind: temperature_ramp, temperature_target_C: 80.0, rate_C_per_min: 6.0, control: strain}
      - {name: compress_80, kind: strain_ramp, strain_target: -0.20, duration_s: 100.0}
      - {name: cool_40, kind: temperature_ramp, temperature_target_C: 40.0, rate_C_per_min: 6.0, control: strain}
      - {name: release, kind: release, duration_s: 60.0}
      - {name: heat, kind: temperature_ramp, temperature_target_C: 170.0, rate_C_per_min: 1.0, control: force}
  output:
    recovery_snapshots_C: [70.0, 85.0, 100.0, 125.0, 150.0]   # Fig. 8 (plus 40 and 170)
    snapshot_every: 10        # a snapshot every 10 steps besides the named ones
    tile: 3                   # Fig. 8: cells tiled 3 x 3

# --- Report and tolerance checks ----------------------------------------------------------
report:
  configuration: default      # selects the checks of tests/tolerances.yaml that apply (default: dataset.name)
  tolerances: tests/tolerances.yaml
