$schema: "https://json-schema.org/draft/2020-12/schema"
# Referred to as step_control.schema.yaml#/$defs/step_control: a $ref to a file's root would be validated by a
# fresh validator (its $schema), which drops the defaults Snakemake's validate fills in.
$ref: "#/$defs/step_control"
$defs:
  step_control:
    title: step control
    description: >-
      smpvisco.mechanics.uniaxial.StepControl (config.yaml `recovery.step_control`): steps of
      the uniaxial strip simulations; every step size scales with step_factor. The only place
      its defaults are written (the dataclass and the workflow take them from here).
    type: object
    additionalProperties: false
    properties:
      step_factor: {type: number, exclusiveMinimum: 0, default: 1.0, description: "scales every step size (halving it halves every step)"}
      first_step_s: {type: number, exclusiveMinimum: 0, default: 0.05, description: first step after every change of segment, then geometric growth}
      growth: {type: number, minimum: 1, default: 1.25, description: "ratio of a step to the one before, from first_step_s after each change of segment"}
      max_time_step_s: {type: number, exclusiveMinimum: 0, default: 60.0, description: "largest time step (s)"}
      max_temperature_step_C: {type: number, exclusiveMinimum: 0, default: 0.5, description: "largest temperature change per step (degC)"}
      max_strain_step: {type: number, exclusiveMinimum: 0, default: 0.005, description: "largest strain change per step"}
      gauss_points: {type: integer, minimum: 1, default: 6, description: "Gauss-Legendre points per sub-interval of the reduced-time quadrature"}
      max_log10a_per_subinterval: {type: number, exclusiveMinimum: 0, default: 0.25, description: "widest sub-interval of that quadrature, in decades of a(T)"}
