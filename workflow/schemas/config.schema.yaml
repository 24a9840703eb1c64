$schema: "https://json-schema.org/draft/2020-12/schema"
description: Science parameters of the workflow (config.yaml).
type: object
additionalProperties: false
required: [dataset, ingest, mastercurve, spectrum, prony, dma, paper]

properties:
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
      format: {type: string, enum: [segments, long]}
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
      columns:
        type: object
        description: header name of each quantity (segment CSVs; long tables use long_columns)
        additionalProperties: false
        properties:
          time: {type: string}
          temperature: {type: string}
          strain: {type: string}
          stress: {type: string}
      units:
        type: object
        description: unit of each quantity of the segment CSVs when their header has none
        additionalProperties: false
        properties:
          time: {type: string}
          temperature: {type: string}
          strain: {type: string}
          stress: {type: string}
      temperature_sweep:
        type: [string, "null"]
        default: null
        description: measured DMA temperature sweep to compare with (Fig. 3), or null

  stages:
    type: object
    default: {}
    additionalProperties: false
    properties:
      strips: {type: boolean, default: true}
      membrane: {type: boolean, default: true}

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
    default: {}
    additionalProperties: false
    properties:
      T_ref: {type: number, minimum: -150, maximum: 500, default: 160.0}
      refine: {type: boolean, default: true}
      polynomial_order: {type: integer, minimum: 1, maximum: 6, default: 3}
      selected_fit: {type: string, enum: [polynomial, wlf, best], default: polynomial}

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

  dma:
    type: object
    default: {}
    additionalProperties: false
    properties:
      frequency_hz: {type: number, exclusiveMinimum: 0, default: 1.0}
      T_min: {type: number, default: 40.0}
      T_max: {type: number, default: 172.0}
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
    type: object
    description: values the paper reports, for comparison only (never used by analysis)
    default: {}
    properties:
      G_eq: {type: number}
      kappa: {type: number}
      shift_polynomial: {type: [array, "null"], items: {type: number}}
      transition_span_C: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
      tme_programming_C: {type: array, items: {type: number}}
      dual_separation_C: {type: number}
      dual_merge_C: {type: number}
      membrane_sequence_C: {type: array, items: {type: number}, minItems: 4, maxItems: 4}

  protocols:
    type: object
    description: thermo-mechanical protocols of the strip experiments (validated by smpvisco.mechanics.protocols)
  recovery:
    type: object
    description: settings of the uniaxial shape-memory simulations (smpvisco.mechanics.uniaxial, recovery.smk)
    default: {}
    additionalProperties: false
    properties:
      step_control:
        type: object
        default: {}
        additionalProperties: false
        description: smpvisco.mechanics.uniaxial.StepControl; every step size scales with step_factor
        properties:
          step_factor: {type: number, exclusiveMinimum: 0, default: 1.0}
          first_step_s: {type: number, exclusiveMinimum: 0, default: 0.05}
          growth: {type: number, minimum: 1, default: 1.25}
          max_time_step_s: {type: number, exclusiveMinimum: 0, default: 60.0}
          max_temperature_step_C: {type: number, exclusiveMinimum: 0, default: 0.5}
          max_strain_step: {type: number, exclusiveMinimum: 0, default: 0.005}
          gauss_points: {type: integer, minimum: 1}
          max_log10a_per_subinterval: {type: number, exclusiveMinimum: 0}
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
    type: object
    description: finite-element membrane (mesh, solver, protocol; validated by smpvisco.fe)
    required: [geometry, mesh, protocol]
    properties:
      mesh_key: {type: string, enum: [mesh, mesh_ci, mesh_fine], default: mesh}
      in_plane: {type: string, enum: [fixed, free], default: fixed}
      recovery_segment: {type: string, default: heat}
  report:
    type: object
    default: {}
    additionalProperties: false
    properties:
      configuration: {type: string, default: default, description: name used to select tolerance checks}
      tolerances: {type: string, default: tests/tolerances.yaml}
