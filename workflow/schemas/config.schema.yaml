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
    type: object
    additionalProperties: false
    required: [name, format, path]
    properties:
      name:
        type: string
        # Shown in figures and embedded in the Snakemake report's <script> element: text
        # only, no markup characters (< > & quotes, backslash).
        pattern: "^[A-Za-z0-9_$][A-Za-z0-9 _.,:()\\[\\]{}$^+-]*$"
        maxLength: 80
      format: {type: string, enum: [segments, long, master_curve, frequency]}
      path: {type: string, minLength: 1, description: folder of segment CSVs or one long table}
      pattern: {type: string, default: "*.csv"}
      long_columns:
        type: object
        default: {}
        additionalProperties: false
        properties:
          time: {type: string, default: time}
          modulus: {type: string, default: modulus}
          temperature: {type: string, default: temperature}
          segment: {type: string, default: segment}
      long_units:
        type: object
        description: units of the long table's columns when its header has none
        additionalProperties: false
        properties:
          time: {type: string}
          modulus: {type: string}
          temperature: {type: string}
      temperature_sweep:
        type: [string, "null"]
        default: null
        description: measured DMA temperature sweep to compare with (Fig. 3), or null
      # master_curve / frequency inputs (smpvisco.identification.tables, master_input,
      # frequency). No defaults: absent keys stay absent, as the segment reader refuses them.
      shift_factors:
        type: [string, "null"]
        description: "master_curve only: shift factors the curve was built with (or null)"
      columns:
        type: object
        description: "role -> column name. Segment CSVs: time, temperature, strain, stress (the reader refuses other roles); master_curve / frequency: time, frequency, modulus, storage, loss, complex, tan_delta, temperature, segment"
        additionalProperties: {type: string}
      units:
        type: object
        description: "role -> unit for headers without one (segment CSVs, master_curve, frequency)"
        additionalProperties: {type: string}
      sheet:
        type: [string, integer, "null"]
        description: spreadsheet sheet (default the first)

  stages:
    type: object
    default: {}
    additionalProperties: false
    properties:
      # the strip and membrane protocols are the paper's experiments (config.yaml switches
      # them on and defines them)
      strips: {type: boolean, default: false}
      membrane: {type: boolean, default: false}
      uncertainty: {type: boolean, default: true, description: bootstrap bands of the identification}

  uncertainty:
    type: object
    default: {}
    additionalProperties: false
    description: parametric bootstrap of the identification (smpvisco.analysis.bootstrap)
    properties:
      replicates: {type: integer, minimum: 2, default: 50}
      replicates_per_job: {type: integer, minimum: 1, default: 10}
      refined_terms_factor: {type: integer, minimum: 2, default: 4, description: "terms of the refined card (discretisation error) per configured term"}
      seed: {type: integer, minimum: 0, default: 20261215}
      levels:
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
          replicates: {type: integer, minimum: 2, default: 20}
          map:
            type: object
            default: {}
            additionalProperties: false
            description: "T at 10/50/90 % recovery over programming temperatures and heating rates (target `tm_map`)"
            properties:
              programming_C:
                type: object
                default: {start: 60.0, stop: 170.0, step: 5.0}
                additionalProperties: false
                required: [start, stop, step]
                properties:
                  start: {type: number}
                  stop: {type: number}
                  step: {type: number, exclusiveMinimum: 0}
              heating_rates_C_per_min:
                type: array
                minItems: 1
                items: {type: number, exclusiveMinimum: 0}
                default: [0.5, 1.0, 2.0, 5.0]
              rate_segment: {type: string, default: recover}
              replicates: {type: integer, minimum: 0, default: 10}
              levels:
                type: array
                items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
                default: [0.9]
      membrane:
        type: object
        default: {}
        additionalProperties: false
        description: "bands on the membrane's claim-8 temperatures (opt-in target `membrane_bands`, ~75 s of CPU per replicate on the default mesh)"
        properties:
          replicates: {type: integer, minimum: 2, default: 8, description: "the first replicates whose cards run the membrane protocol (at most uncertainty.replicates)"}
      coverage:
        type: object
        default: {}
        additionalProperties: false
        description: coverage of the bands on the virtual specimen (target `coverage`)
        properties:
          realisations: {type: integer, minimum: 1, default: 50, description: "K; the 80-97 % criterion passes a calibrated 90 % band with probability 0.84 at K = 20, 0.96 at K = 50"}
          replicates: {type: integer, minimum: 2, default: 30}
          seed: {type: integer, minimum: 0, default: 1000}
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
            description: "ensemble mode: realisation k's truth from default_rng([seed, k]) around the truth file's (smpvisco.synthetic.virtual.perturbed_truth)"
            properties:
              seed: {type: integer, minimum: 0, default: 2015}
              centre_sd_decades: {type: number, minimum: 0, default: 0.5, description: "SD of each process centre's shift, decades of tau"}
              width_log_sd: {type: number, minimum: 0, default: 0.1, description: "widths scaled by exp(N(0, s))"}
              weight_log_sd: {type: number, minimum: 0, default: 0.2, description: "weights scaled by exp(N(0, s)), then renormalised"}
              E_inf_log_sd: {type: number, minimum: 0, default: 0.1, description: "E_inf scaled by exp(N(0, s))"}
              shift_relative_sd: {type: number, minimum: 0, default: 0.05, description: "log10 a(T) - log10 a(T_ref) scaled by 1 + N(0, s); a draw not decreasing over the visited temperatures is redrawn"}

  ingest:
    type: object
    default: {}
    additionalProperties: false
    properties:
      trim_rise_times: {type: number, minimum: 0, default: 10}
      min_time_s: {type: number, minimum: 0, default: 0.0}
      points_per_decade: {type: integer, minimum: 2, maximum: 200, default: 20}
      min_points: {type: integer, minimum: 3, default: 10}
      temperature_tolerance_C: {type: number, exclusiveMinimum: 0, default: 1.0}

  mastercurve:
    type: object
    additionalProperties: false
    required: [T_ref]
    properties:
      T_ref: {type: number, minimum: -150, maximum: 500, description: "reference temperature (degC), inside the measured range"}
      refine: {type: boolean, default: true}
      polynomial_order: {type: integer, minimum: 1, maximum: 6, default: 3}
      selected_fit:
        type: string
        enum: [polynomial, wlf, arrhenius, best]
        default: best
        description: "the shift law the card carries; best: lowest AICc of the weighted fits (docs/method.md)"

  spectrum:
    type: object
    default: {}
    additionalProperties: false
    properties:
      polynomial_order: {type: integer, minimum: 2, maximum: 15, default: 7}
      grid_points_per_decade: {type: integer, minimum: 5, maximum: 1000, default: 50}
      ss_method: {type: string, enum: [paper, moment_matched], default: paper}
      nnls_points_per_decade: {type: number, exclusiveMinimum: 0, maximum: 20, default: 4}
      nnls_rule: {type: string, enum: [gcv], default: gcv}

  prony:
    type: object
    default: {}
    additionalProperties: false
    properties:
      n_terms: {type: integer, minimum: 2, maximum: 200, default: 28}
      spectrum_route: {type: string, enum: [schwarzl_staverman, nnls], default: schwarzl_staverman}
      E_eq_rule: {type: string, enum: [min_measured, polynomial_at_tmax], default: min_measured}
      E_glassy_rule: {type: string, enum: [max_measured, polynomial_at_tmin], default: max_measured}
      nu_rubbery: {type: number, exclusiveMinimum: -1, maximum: 0.5, default: 0.5}
      nu_glassy: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 0.5, default: 0.35}
      margin_decades: {type: number, minimum: 0, maximum: 5, default: 0.0}
      on_negative: {type: string, enum: [merge, raise, keep], default: merge}
      negative_tolerance: {type: number, minimum: 0, maximum: 1, default: 0.05}

  prony_least_squares:          # smpvisco.identification.prony_fit (beside the staircase)
    type: object
    default: {}
    additionalProperties: false
    properties:
      card: {type: boolean, default: true, description: "true: prony.json from this route (the paper's staircase is written beside it; config.yaml: false, the paper's route)"}
      n_terms:
        oneOf:
          - {type: integer, minimum: 2, maximum: 200}
          - {type: string, enum: [auto]}
        default: auto
      refine_tau: {type: boolean, default: true}
      E_eq: {type: string, enum: [rule, fitted], default: rule, description: "rule: prony.E_eq_rule"}
      fit_to: {type: string, enum: [both, storage, loss], default: both, description: "frequency inputs: the card fitted to E' and E'' jointly or to one alone (the other implied and reported); storage-only data are fitted to E'"}
      auto:
        type: object
        default: {}
        additionalProperties: false
        properties:
          criterion: {type: string, enum: [target, bic, discrepancy], default: target, description: "target: smallest N meeting target_rms_log10E, else where more terms no longer improve the fit; bic; discrepancy: smallest N at 1.1 x the measured points' noise (smpvisco.identification.n_choice)"}
          target_rms_log10E: {type: number, exclusiveMinimum: 0, default: 0.004}
          n_min: {type: integer, minimum: 2, default: 2}
          max_per_decade: {type: number, exclusiveMinimum: 0, maximum: 10, default: 2.0}

  dma:
    type: object
    default: {}
    additionalProperties: false
    properties:
      frequency_hz: {type: number, exclusiveMinimum: 0, default: 1.0}
      T_min: {type: [number, "null"], default: null, description: "null: the lowest temperature of the measured segments or frequency sweeps (of the shift factors)"}
      T_max: {type: [number, "null"], default: null, description: "null: their highest temperature"}
      dT: {type: number, exclusiveMinimum: 0, default: 0.5}
      cell_average: {type: boolean, default: true}
      transition_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.1}
      min_prominence: {type: number, minimum: 0, maximum: 1, default: 0.02}

  evaluation:
    type: object
    default: {}
    additionalProperties: false
    properties:
      truth:
        type: [string, "null"]
        default: null
        description: truth YAML of a synthetic specimen (report and checks only), or null

  paper:
    type: [object, "null"]
    description: >-
      values the paper reports, for comparison only (never used by analysis). Absent, null
      or {}: no paper claims and no paper curves; a value absent or null: its claims are
      not applicable
    default: {}
    properties:
      G_eq: {type: [number, "null"]}
      kappa: {type: [number, "null"]}
      shift_polynomial: {type: [array, "null"], items: {type: number}}
      transition_span_C: {type: [array, "null"], items: {type: number}, minItems: 2, maxItems: 2}
      tme_programming_C: {type: [array, "null"], items: {type: number}}
      dual_separation_C: {type: [number, "null"]}
      dual_merge_C: {type: [number, "null"]}
      membrane_sequence_C: {type: [array, "null"], items: {type: number}, minItems: 4, maxItems: 4}

  protocols:
    description: thermo-mechanical protocols of the strip experiments (smpvisco.mechanics.protocols)
    $ref: "../../src/smpvisco/core/schemas/protocol.schema.yaml#/$defs/families"
  recovery:
    type: object
    description: settings of the uniaxial shape-memory simulations (smpvisco.mechanics.uniaxial, recovery.smk)
    default: {}
    additionalProperties: false
    properties:
      step_control:
        description: smpvisco.mechanics.uniaxial.StepControl; every step size scales with step_factor
        $ref: "../../src/smpvisco/core/schemas/step_control.schema.yaml#/$defs/step_control"
        default: {}
      convergence_step_factor:
        type: number
        exclusiveMinimum: 0
        default: 0.5
        description: each run is repeated with step_factor times this; the change is reported
      metrics:
        type: object
        default: {}
        additionalProperties: false
        properties:
          unload_segment: {type: string, default: unload}
          recovery_segment: {type: string, default: recover}
          levels:
            type: array
            items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
            minItems: 1
            default: [0.1, 0.5, 0.9]
            description: recovery ratios whose temperatures are reported; the smallest is the activation
          rate_smoothing_C: {type: number, exclusiveMinimum: 0, default: 3.0}
      snapshot_segment: {type: string, default: cool, description: Fig. 4b snapshot (end of this segment)}
      dual_threshold_strain: {type: number, exclusiveMinimum: 0, default: 0.01}
      dual_measure: {type: string, enum: [strain, recovered_strain, recovery_ratio], default: strain}
      dual_separation:
        type: array
        items: {type: string}
        minItems: 2
        maxItems: 2
        default: [dual_155_85, dual_120_85]
      dual_merge:
        type: array
        items: {type: string}
        minItems: 2
        maxItems: 2
        default: [dual_155_120, dual_155_85]
      claims:
        type: object
        default: {}
        additionalProperties: false
        properties:
          temperature_memory_family: {type: string, default: temperature_memory}
          programming_parameter: {type: string, default: Td}
          multi_stage_case: {type: string, default: multi_stage}
          dual_family: {type: string, default: dual_programming}
          dual_parameters:
            type: array
            items: {type: string}
            minItems: 2
            maxItems: 2
            default: [T1, T2]
          dual_reference_case: {type: [string, "null"], default: tme_120}
      virtual:
        type: object
        default: {}
        additionalProperties: false
        properties:
          n_branches: {type: integer, minimum: 200, maximum: 2000, default: 240}
      n_study:
        type: object
        default: {}
        additionalProperties: false
        properties:
          n_terms:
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
    description: finite-element membrane (smpvisco.fe); defaults in the package's schema
    $ref: "../../src/smpvisco/core/schemas/membrane.schema.yaml#/$defs/membrane"
  report:
    type: object
    default: {}
    additionalProperties: false
    properties:
      configuration: {type: [string, "null"], default: null, description: "name used to select tolerance checks (null: the dataset's name)"}
      tolerances: {type: string, default: tests/tolerances.yaml}
