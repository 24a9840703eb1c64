$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  Science parameters of the workflow (config.yaml). The sections the package reads itself
  (protocols, recovery.step_control, membrane) refer to the package's schemas in
  src/smpvisco/core/schemas/, which hold their defaults: one place for each default.
  The defaults here fit any amorphous polymer (shift law chosen by the data, DMA range from
  the data, no paper claims); the paper's layer (its values, its cubic shift, 40-172 degC,
  the strip and membrane protocols) is set explicitly by the reproduction config.yaml.
type: object
additionalProperties: false
required: [dataset, mastercurve]

properties:
  base:
    enum: [config.yaml, null]
    description: >-
      what lies under this config: config.yaml (the reproduction, default for a config given
      with --configfile) or null (this config stands alone on the schema's defaults)
  dataset:
    description: "the measured data: where they are, in which format, how their columns are named"
    type: object
    additionalProperties: false
    required: [name, format, path]
    properties:
      name:
        description: "the dataset's name, shown in the figures and the report's title: letters, digits, spaces and _ . , : ( ) [ ] { } $ ^ + - (no markup characters), at most 80 characters"
        type: string
        # Shown in figures and embedded in the Snakemake report's <script> element: text
        # only, no markup characters (< > & quotes, backslash).
        pattern: "^[A-Za-z0-9_$][A-Za-z0-9 _.,:()\\[\\]{}$^+-]*$"
        maxLength: 80
      format: {type: string, enum: [segments, long, master_curve, frequency], description: "segments: isothermal relaxation segments, one CSV each; long: one table of time, modulus, temperature and segment id; frequency: isothermal frequency sweeps; master_curve: a master curve already shifted to T_ref, optionally with its shift factors"}
      # Free text that reaches the rules' params, hence the Snakemake report's <script>
      # element: no angle brackets in paths, patterns, column names or units.
      path: {type: string, minLength: 1, pattern: "^[^<>]*$", description: "where the data are, relative to the project: a folder (segments, frequency) or one file (long, master_curve, frequency)"}
      pattern: {type: string, default: "*.csv", pattern: "^[^<>]*$", description: "file names read from a `path` folder (a glob)"}
      long_columns:
        description: "format long: the table's column for each role"
        type: object
        default: {}
        additionalProperties: false
        properties:
          time: {type: string, default: time, pattern: "^[^<>]*$", description: "column of the time"}
          modulus: {type: string, default: modulus, pattern: "^[^<>]*$", description: "column of the relaxation modulus"}
          temperature: {type: string, default: temperature, pattern: "^[^<>]*$", description: "column of the temperature"}
          segment: {type: string, default: segment, pattern: "^[^<>]*$", description: "column of the segment id (one id per isothermal segment)"}
      long_units:
        type: object
        description: units of the long table's columns when its header has none
        additionalProperties: false
        properties:
          time: {type: string, pattern: "^[^<>]*$", description: "unit of the time column (s, min, h)"}
          modulus: {type: string, pattern: "^[^<>]*$", description: "unit of the modulus column (Pa, kPa, MPa, GPa)"}
          temperature: {type: string, pattern: "^[^<>]*$", description: "unit of the temperature column (degC, K)"}
      temperature_sweep:
        type: [string, "null"]
        default: null
        pattern: "^[^<>]*$"
        description: measured DMA temperature sweep to compare with (Fig. 3), or null
      # master_curve / frequency inputs (smpvisco.identification.formats: role_table,
      # master_curve, shift_factors, sweeps). No defaults: absent keys stay absent, as the segment reader refuses them.
      shift_factors:
        type: [string, "null"]
        pattern: "^[^<>]*$"
        description: "master_curve only: file of the shift factors the curve was built with (or null)"
      columns:
        type: object
        description: "role -> column name. Segment CSVs: time, temperature, strain, stress (the reader refuses other roles); master_curve / frequency: time, frequency, modulus, storage, loss, complex, tan_delta, temperature, segment"
        additionalProperties: {type: string, pattern: "^[^<>]*$", description: "the column's name in the file"}
      units:
        type: object
        description: "role -> unit for headers without one (segment CSVs, master_curve, frequency)"
        additionalProperties: {type: string, pattern: "^[^<>]*$", description: "the unit of that role's column (s, min, h, Hz, rad/s, Pa, kPa, MPa, GPa, degC, K, %, -)"}
      sheet:
        type: [string, integer, "null"]
        pattern: "^[^<>]*$"
        description: spreadsheet sheet (default the first)
      header_rows:
        type: integer
        minimum: 1
        maximum: 2
        description: "master_curve / frequency: rows of the header, 1 (names, units in them) or 2 (names, then a row of units); default detected"
      temperature_column:
        enum: [measured, setpoint]
        description: "frequency: the temperature used when a file has a measured and a set-point column (default measured; both are recorded in the ingest report and checked against each other)"

  stages:
    description: "optional stages; the identification chain (Figs. 1-3) always runs"
    type: object
    default: {}
    additionalProperties: false
    properties:
      # the strip and membrane protocols are the paper's experiments (config.yaml switches
      # them on and defines them)
      strips: {type: boolean, default: false, description: "run the strip protocols of `protocols:` (temperature memory, multi-stage recovery, dual programming; Figs. 4-6)"}
      membrane: {type: boolean, default: false, description: "run the finite-element membrane of `membrane:` (Figs. 7-8)"}
      uncertainty: {type: boolean, default: true, description: "bootstrap bands on the identified quantities (docs/uncertainty.md)"}

  uncertainty:
    type: object
    default: {}
    additionalProperties: false
    description: parametric bootstrap of the identification from the noise measured in the data (docs/uncertainty.md)
    properties:
      replicates: {type: integer, minimum: 2, default: 50, description: "R: bootstrap replicates of the data, each run through the identification chain"}
      replicates_per_job: {type: integer, minimum: 1, default: 10, description: "replicates per Snakemake job (the unit a cluster run fans out)"}
      refined_terms_factor: {type: integer, minimum: 2, default: 4, description: "terms of the refined card (discretisation error) per configured term"}
      seed: {type: integer, minimum: 0, default: 20261215, description: "replicate r draws its noise from default_rng([seed, r])"}
      levels:
        description: "central probability of each band (0.9: between the 5 % and 95 % percentiles)"
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        default: [0.9, 0.95]
      strips:
        type: object
        default: {}
        additionalProperties: false
        description: bands on the strip predictions and the temperature-memory map
        properties:
          replicates: {type: integer, minimum: 2, default: 20, description: "replicate cards that run the strip protocols (bands on Figs. 4-6)"}
          map:
            type: object
            default: {}
            additionalProperties: false
            description: "T at 10/50/90 % recovery over programming temperatures and heating rates (target `tm_map`)"
            properties:
              programming_C:
                description: "grid of programming temperatures (degC)"
                type: object
                default: {start: 60.0, stop: 170.0, step: 5.0}
                additionalProperties: false
                required: [start, stop, step]
                properties:
                  start: {type: number, description: "first programming temperature (degC)"}
                  stop: {type: number, description: "last programming temperature (degC)"}
                  step: {type: number, exclusiveMinimum: 0, description: "spacing of the programming temperatures (degC)"}
              heating_rates_C_per_min:
                description: "heating rates of the recovery (degC/min)"
                type: array
                minItems: 1
                items: {type: number, exclusiveMinimum: 0}
                default: [0.5, 1.0, 2.0, 5.0]
              rate_segment: {type: string, default: recover, description: "the heating segment of the temperature-memory template whose rate the map varies"}
              replicates: {type: integer, minimum: 0, default: 10, description: "replicate cards whose maps give the map's bands (0: no bands)"}
              levels:
                description: "central probability of the map's bands"
                type: array
                items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
                default: [0.9]
      membrane:
        type: object
        default: {}
        additionalProperties: false
        description: "bands on the membrane's claim-8 temperatures (opt-in target `membrane_bands`)"
        properties:
          replicates: {type: integer, minimum: 2, default: 8, description: "the first replicates whose cards run the membrane protocol (at most uncertainty.replicates)"}
      coverage:
        type: object
        default: {}
        additionalProperties: false
        description: coverage of the bands on the virtual specimen (target `coverage`)
        properties:
          realisations: {type: integer, minimum: 1, default: 50, description: "K; the 80-97 % criterion passes a calibrated 90 % band with probability 0.84 at K = 20, 0.96 at K = 50"}
          replicates: {type: integer, minimum: 2, default: 30, description: "R: bootstrap replicates per realisation"}
          seed: {type: integer, minimum: 0, default: 1000, description: "realisation k draws its raw-data noise with seed + k"}
          bootstrap_seed: {type: integer, minimum: 0, default: 7, description: "realisation k's replicate r draws from default_rng([bootstrap_seed + k, r])"}
          strip_replicates: {type: integer, minimum: 0, default: 10, description: "replicates whose temperature-memory runs judge the activation temperature (0: not judged)"}
          truths:
            type: string
            enum: [fixed, ensemble]
            default: fixed
            description: "fixed: every realisation is the truth file's specimen with new noise (bands judged on one material: bias-dominated rows are bounds, not coverages); ensemble: realisation k draws its own truth (truth_perturbation), so the coverage is a frequency over materials (docs/uncertainty.md)"
          truth_perturbation:
            type: object
            default: {}
            additionalProperties: false
            description: "ensemble mode: realisation k's truth from default_rng([seed, k]) around the truth file's (smpvisco.synthetic.truth_ensemble.perturbed_truth)"
            properties:
              seed: {type: integer, minimum: 0, default: 2015, description: "seed of the drawn truths"}
              centre_sd_decades: {type: number, minimum: 0, default: 0.5, description: "SD of each process centre's shift, decades of tau"}
              width_log_sd: {type: number, minimum: 0, default: 0.1, description: "widths scaled by exp(N(0, s))"}
              weight_log_sd: {type: number, minimum: 0, default: 0.2, description: "weights scaled by exp(N(0, s)), then renormalised"}
              E_inf_log_sd: {type: number, minimum: 0, default: 0.1, description: "E_inf scaled by exp(N(0, s))"}
              shift_relative_sd: {type: number, minimum: 0, default: 0.05, description: "log10 a(T) - log10 a(T_ref) scaled by 1 + N(0, s); a draw not decreasing over the visited temperatures is redrawn"}

  ingest:
    description: "validation, trimming and log-resampling of the raw segments"
    type: object
    default: {}
    additionalProperties: false
    properties:
      trim_rise_times: {type: number, minimum: 0, default: 10, description: "drop the start of each segment up to this many rise times (the strain-rise transient)"}
      min_time_s: {type: number, minimum: 0, default: 0.0, description: "drop earlier times (s); a lower cut for data without rise-time information (format long)"}
      points_per_decade: {type: integer, minimum: 2, maximum: 200, default: 20, description: "log-uniform resampling density (points per decade of time)"}
      min_points: {type: integer, minimum: 3, default: 10, description: "fewest points a segment may keep after trimming; fewer stop the run"}
      temperature_tolerance_C: {type: number, exclusiveMinimum: 0, default: 1.0, description: "a temperature reading farther than this (degC) from its segment's median stops the run"}

  mastercurve:
    description: "time-temperature superposition: reference temperature and shift law"
    type: object
    additionalProperties: false
    required: [T_ref]
    properties:
      T_ref: {type: number, minimum: -150, maximum: 500, description: "reference temperature (degC), inside the measured range"}
      refine: {type: boolean, default: true, description: "after the neighbour-pair shifts, solve all overlapping pairs together"}
      polynomial_order: {type: integer, minimum: 1, maximum: 6, default: 3, description: "order of the polynomial shift law log10 a(T) (3: the cubic of the paper's eq. 10)"}
      selected_fit:
        type: string
        enum: [polynomial, wlf, arrhenius, piecewise, table, best]
        default: best
        description: "the shift law the card carries; piecewise: Arrhenius below T_g, WLF above; table: the measured factors, monotone cubic between them; best: lowest AICc of the weighted fits, degenerate WLF and the table left out (docs/method.md)"
      T_g: {type: [number, "null"], default: null, description: "transition temperature (degC) of the piecewise law; null: fitted inside the data"}

  spectrum:
    description: "continuous relaxation spectrum (eqs. 4-6) and its NNLS cross-check"
    type: object
    default: {}
    additionalProperties: false
    properties:
      polynomial_order: {type: integer, minimum: 2, maximum: 15, default: 7, description: "order of the log-log polynomial fitted to the master curve (paper: 7)"}
      grid_points_per_decade: {type: integer, minimum: 5, maximum: 1000, default: 50, description: "points per decade of tau at which h and H are evaluated"}
      ss_method: {type: string, enum: [paper, moment_matched], default: paper, description: "paper: Schwarzl-Staverman eq. 5 as printed; moment_matched: its third-order variant (docs/method.md)"}
      nnls_points_per_decade: {type: number, exclusiveMinimum: 0, maximum: 20, default: 4, description: "relaxation times per decade of the regularised NNLS spectrum (the cross-check route)"}
      nnls_rule: {type: string, enum: [gcv], default: gcv, description: "choice of the NNLS regularisation parameter (gcv: generalised cross-validation)"}

  prony:
    description: "the staircase Prony series (eqs. 7-9) and the card's elastic constants"
    type: object
    default: {}
    additionalProperties: false
    properties:
      n_terms: {type: integer, minimum: 2, maximum: 200, default: 28, description: "N: terms of the staircase (about one per decade of the master curve)"}
      spectrum_route: {type: string, enum: [schwarzl_staverman, nnls], default: schwarzl_staverman, description: "the spectrum H the staircase is built on: schwarzl_staverman (paper) or nnls"}
      E_eq_rule: {type: string, enum: [min_measured, polynomial_at_tmax], default: min_measured, description: "E_eq: the smallest measured modulus (min_measured, paper) or the polynomial at the longest time (polynomial_at_tmax)"}
      E_glassy_rule: {type: string, enum: [max_measured, polynomial_at_tmin], default: max_measured, description: "E_glassy: the largest measured modulus (max_measured, paper) or the polynomial at the shortest time (polynomial_at_tmin); E_neq = E_glassy - E_eq"}
      nu_rubbery: {type: number, exclusiveMinimum: -1, maximum: 0.5, default: 0.5, description: "Poisson's ratio of the equilibrium branch: G_eq = E_eq / (2 (1 + nu))"}
      nu_glassy: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 0.5, default: 0.35, description: "Poisson's ratio of the non-equilibrium branches: G_i = E_i / (2 (1 + nu)), kappa = E_neq / (3 (1 - 2 nu))"}
      margin_decades: {type: number, minimum: 0, maximum: 5, default: 0.0, description: "decades by which [tau_min, tau_max] extends beyond half the shortest and longest reduced time"}
      on_negative: {type: string, enum: [merge, raise, keep], default: merge, description: "negative staircase terms: merge into a neighbour, raise (stop the run) or keep"}
      negative_tolerance: {type: number, minimum: 0, maximum: 1, default: 0.05, description: "the identification stops when the negative terms exceed this fraction of E_neq"}

  prony_least_squares:          # smpvisco.identification.prony_fit (beside the staircase)
    description: "Prony series by non-negative least squares on the master curve, beside the staircase"
    type: object
    default: {}
    additionalProperties: false
    properties:
      card: {type: boolean, default: true, description: "true: prony.json from this route (the paper's staircase is written beside it; config.yaml: false, the paper's route)"}
      n_terms:
        description: "N: an integer >= 2, or auto (the smallest N that meets prony_least_squares.auto)"
        oneOf:
          - {type: integer, minimum: 2, maximum: 200}
          - {type: string, enum: [auto]}
        default: auto
      refine_tau: {type: boolean, default: true, description: "after the fit on the fixed tau grid, free the relaxation times too (bounded least squares)"}
      E_eq: {type: string, enum: [rule, fitted], default: rule, description: "E_eq of the card: rule (by prony.E_eq_rule, as the staircase) or fitted with the other moduli"}
      fit_to: {type: string, enum: [both, storage, loss], default: both, description: "frequency inputs: the card fitted to E' and E'' jointly or to one alone (the other implied and reported); data of one modulus (E', E'' or |E*|) are fitted to it"}
      smooth: {type: string, enum: [none, gcv, lcurve], default: none, description: "none: the least-squares card as fitted (sparse: NNLS keeps few terms); gcv or lcurve: a smooth card instead, non-negative moduli on smooth_terms_per_decade terms per decade with a second-difference (Tikhonov) penalty, lambda by generalised cross-validation (gcv, recommended) or the L-curve corner (lcurve); fitted to the same points, refine_tau not applied (smpvisco.identification.tikhonov)"}
      smooth_terms_per_decade: {type: number, exclusiveMinimum: 0, maximum: 20, default: 5, description: "terms per decade of the smooth card's tau grid (smooth: gcv or lcurve)"}
      auto:
        description: "how N is chosen when n_terms is auto"
        type: object
        default: {}
        additionalProperties: false
        properties:
          criterion: {type: string, enum: [target, bic, discrepancy], default: target, description: "target: the smallest N whose RMS meets target_rms_log10E, else the smallest within 5 % of the lowest RMS; bic: the smallest BIC; discrepancy: the smallest N at 1.1 x the measured points' noise (smpvisco.identification.n_choice)"}
          target_rms_log10E: {type: number, exclusiveMinimum: 0, default: 0.004, description: "RMS of log10 E (decades) that N must reach (criterion target)"}
          n_min: {type: integer, minimum: 2, default: 2, description: "smallest N tried"}
          max_per_decade: {type: number, exclusiveMinimum: 0, maximum: 10, default: 2.0, description: "largest N tried, per decade of the master curve's time span"}

  dma:
    description: "the predicted DMA temperature sweep (eq. 11)"
    type: object
    default: {}
    additionalProperties: false
    properties:
      frequency_hz: {type: number, exclusiveMinimum: 0, default: 1.0, description: "frequency of the predicted sweep (Hz)"}
      T_min: {type: [number, "null"], default: null, description: "lowest temperature of the predicted sweep (degC); null: the lowest temperature of the measured segments or frequency sweeps (of the shift factors)"}
      T_max: {type: [number, "null"], default: null, description: "highest temperature of the predicted sweep (degC); null: the highest measured temperature"}
      dT: {type: number, exclusiveMinimum: 0, default: 0.5, description: "temperature step of the predicted sweep (degC)"}
      cell_average: {type: boolean, default: true, description: "transition metrics on eq. 11 averaged over one tau spacing (the raw eq. 11 ripples with the spacing; both are plotted)"}
      transition_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.1, description: "onset and end of the glass transition: where tan d crosses its glassy baseline plus this fraction of the peak height"}
      min_prominence: {type: number, minimum: 0, maximum: 1, default: 0.02, description: "a tan d peak must stand out by this fraction of the tan d range"}

  evaluation:
    description: "comparison with a known truth (synthetic specimens only)"
    type: object
    default: {}
    additionalProperties: false
    properties:
      truth:
        type: [string, "null"]
        default: null
        pattern: "^[^<>]*$"
        description: truth YAML of a synthetic specimen (report and checks only), or null
      independent_shift_factors:
        type: [string, "null"]
        default: null
        pattern: "^[^<>]*$"
        description: "shift factors of these data found independently of this workflow (another program's, the instrument's), at the same T_ref; the coverage_real target reports our factors' z-scores against them, or null"

  paper:
    type: [object, "null"]
    description: >-
      values the paper reports, for comparison only (never used by analysis). Absent, null
      or {}: no paper claims and no paper curves; a value absent or null: its claims are
      not applicable
    default: {}
    properties:
      G_eq: {type: [number, "null"], description: "the paper's equilibrium shear modulus (MPa)"}
      kappa: {type: [number, "null"], description: "the paper's bulk modulus (MPa)"}
      shift_polynomial: {type: [array, "null"], items: {type: number}, description: "the paper's eq. 10: coefficients of log10 a(T), T in degC, highest power first"}
      transition_span_C: {type: [array, "null"], items: {type: number}, minItems: 2, maxItems: 2, description: "the paper's glass-transition span from tan d: onset and end (degC)"}
      tme_programming_C: {type: [array, "null"], items: {type: number}, description: "programming temperatures of the paper's temperature-memory test (degC)"}
      dual_separation_C: {type: [number, "null"], description: "temperature where the paper's dual-programming curves separate (degC)"}
      dual_merge_C: {type: [number, "null"], description: "temperature where the paper's dual-programming curves merge (degC)"}
      membrane_sequence_C: {type: [array, "null"], items: {type: number}, minItems: 4, maxItems: 4, description: "the paper's four temperatures of the membrane's recovery sequence (degC)"}

  protocols:
    description: "thermo-mechanical protocols of the strip experiments, by name (docs/protocols.md)"
    $ref: "../../src/smpvisco/core/schemas/protocol.schema.yaml#/$defs/families"
  recovery:
    type: object
    description: numerics and metrics of the uniaxial shape-memory simulations of the strips (docs/method.md)
    default: {}
    additionalProperties: false
    properties:
      step_control:
        description: steps of the strip simulations (smpvisco.mechanics.uniaxial.StepControl); every step size scales with step_factor
        $ref: "../../src/smpvisco/core/schemas/step_control.schema.yaml#/$defs/step_control"
        default: {}
      convergence_step_factor:
        type: number
        exclusiveMinimum: 0
        default: 0.5
        description: each run is repeated with step_factor times this; the change is reported
      metrics:
        description: "recovery metrics of the strip runs"
        type: object
        default: {}
        additionalProperties: false
        properties:
          unload_segment: {type: string, default: unload, description: "the unloading segment: the strain after it is the fixed strain eps_fixed"}
          recovery_segment: {type: string, default: recover, description: "the heating segment whose recovery is measured and compared between protocols"}
          levels:
            type: array
            items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
            minItems: 1
            default: [0.1, 0.5, 0.9]
            description: recovery ratios whose temperatures are reported; the smallest is the activation
          rate_smoothing_C: {type: number, exclusiveMinimum: 0, default: 3.0, description: "window of the moving average of dR/dT (degC)"}
      snapshot_segment: {type: string, default: cool, description: Fig. 4b snapshot (end of this segment)}
      dual_threshold_strain: {type: number, exclusiveMinimum: 0, default: 0.01, description: "difference between two dual-programming curves that counts as separated (claim 7)"}
      dual_measure: {type: string, enum: [strain, recovered_strain, recovery_ratio], default: strain, description: "what the dual-programming claim compares: strain, recovered strain (eps_fixed - eps) or recovery ratio"}
      dual_separation:
        description: "the two cases whose curves must separate (claim 7)"
        type: array
        items: {type: string}
        minItems: 2
        maxItems: 2
        default: [dual_155_85, dual_120_85]
      dual_merge:
        description: "the two cases whose curves must merge (claim 7)"
        type: array
        items: {type: string}
        minItems: 2
        maxItems: 2
        default: [dual_155_120, dual_155_85]
      claims:
        description: "which protocols play which part in claims 4-7 and Figs. 4-6"
        type: object
        default: {}
        additionalProperties: false
        properties:
          temperature_memory_family: {type: string, default: temperature_memory, description: "family of the temperature-memory test (claims 4 and 5, Fig. 4)"}
          programming_parameter: {type: string, default: Td, description: "its case parameter that holds the programming temperature"}
          multi_stage_case: {type: string, default: multi_stage, description: "protocol of the multi-stage recovery (claim 6, Fig. 5)"}
          dual_family: {type: string, default: dual_programming, description: "family of the dual programming (claim 7, Fig. 6)"}
          dual_parameters:
            description: "its case parameters that hold the two programming temperatures"
            type: array
            items: {type: string}
            minItems: 2
            maxItems: 2
            default: [T1, T2]
          dual_reference_case: {type: [string, "null"], default: tme_120, description: "the temperature-memory case whose activation and full recovery the dual separation and merge are compared with (null: none)"}
      virtual:
        description: "virtual experiments: the strip protocols run on the truth material"
        type: object
        default: {}
        additionalProperties: false
        properties:
          n_branches: {type: integer, minimum: 200, maximum: 2000, default: 240, description: "Prony branches of the dense discretisation of the truth spectrum"}
      n_study:
        description: "the identification repeated with N Prony terms (eqs. 8-9)"
        type: object
        default: {}
        additionalProperties: false
        properties:
          n_terms:
            description: "the values of N"
            type: array
            items: {type: integer, minimum: 2, maximum: 200}
            minItems: 1
            default: [5, 10, 20, 40]
          cases:
            type: [array, "null"]
            items: {type: string}
            default: null
            description: protocol cases of the N study; null = the temperature-memory family
  membrane:
    description: the finite-element membrane with a periodic array of holes (docs/fe-membrane.md); its defaults live in the package's schema
    $ref: "../../src/smpvisco/core/schemas/membrane.schema.yaml#/$defs/membrane"
  report:
    description: "the report and its tolerance checks"
    type: object
    default: {}
    additionalProperties: false
    properties:
      # Embedded in the Snakemake report's <script> element (a rule's params): text only,
      # the dataset name's pattern.
      configuration:
        type: [string, "null"]
        default: null
        pattern: "^[A-Za-z0-9_$][A-Za-z0-9 _.,:()\\[\\]{}$^+-]*$"
        maxLength: 80
        description: "name used to select tolerance checks (null: the dataset's name): the dataset name's characters, at most 80"
      tolerances: {type: string, default: tests/tolerances.yaml, pattern: "^[^<>]*$", description: "file of the tolerance checks (its format: src/smpvisco/core/schemas/tolerances.schema.yaml)"}
      compare_with:
        type: array
        default: []
        description: >-
          finished runs of other specimens whose claims the report puts beside this run's
          (smpvisco.reporting.specimens_section); a workdir is a run's working directory,
          absolute or relative to this run's; read only when given, no input of the rule
        items:
          type: object
          additionalProperties: false
          required: [name, workdir]
          properties:
            # shown in the report: the dataset name's characters
            name: {type: string, pattern: "^[A-Za-z0-9_$][A-Za-z0-9 _.,:()\\[\\]{}$^+-]*$", maxLength: 80, description: the specimen's name in the table}
            workdir: {type: string, minLength: 1, pattern: "^[^<>]*$", description: the run's working directory}
