$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  Thermo-mechanical protocols (smpvisco.mechanics.protocols). A protocol is an initial
  temperature and segments run one after the other. `families` is the `protocols:` section
  of config.yaml: a family with `cases` is a template whose "{parameter}" strings take each
  case's values; a family without cases is one protocol. `protocol` is one protocol
  (config.yaml `membrane.protocol`). Segments have no defaults here on purpose: an omitted
  `control` continues the previous segment's (the code decides, the schema cannot).
$defs:
  number:
    description: expected a number or a "{parameter}" placeholder
    anyOf:
      - {type: number}
      - {$ref: "#/$defs/placeholder"}
  placeholder:
    title: '"{parameter}" placeholder'
    type: string
    pattern: "^\\{[A-Za-z_][A-Za-z0-9_]*\\}$"
  duration:
    allOf: [{$ref: "#/$defs/number"}]
    minimum: 0
  positive:
    allOf: [{$ref: "#/$defs/number"}]
    exclusiveMinimum: 0
  name:
    type: string
    minLength: 1
    description: a non-empty segment name
  control:
    enum: [strain, force]
    description: "control must be strain (hold the axial strain) or force (zero axial force)"

  segment:
    title: segment
    description: a segment (a mapping with a kind)
    type: object
    discriminator: {propertyName: kind}
    oneOf:
      - $ref: "#/$defs/hold"
      - $ref: "#/$defs/strain_ramp"
      - $ref: "#/$defs/temperature_ramp"
      - $ref: "#/$defs/release"
  hold:
    title: hold segment
    description: time passes at constant temperature, at the current strain or at zero force
    type: object
    additionalProperties: false
    required: [kind, duration_s]
    properties:
      name: {$ref: "#/$defs/name"}
      kind: {const: hold}
      control: {$ref: "#/$defs/control"}
      duration_s: {$ref: "#/$defs/duration", description: "length of the hold (s)"}
  strain_ramp:
    title: strain_ramp segment
    type: object
    additionalProperties: false
    required: [kind, strain_target]
    properties:
      name: {$ref: "#/$defs/name"}
      kind: {const: strain_ramp}
      control: {const: strain, description: a strain_ramp is strain-controlled (control strain)}
      strain_target:
        description: engineering strain > -1
        allOf: [{$ref: "#/$defs/number"}]
        exclusiveMinimum: -1
      duration_s: {$ref: "#/$defs/duration", description: "time of the ramp (s)"}
      strain_rate_per_s: {$ref: "#/$defs/positive", description: "engineering strain rate of the ramp (1/s)"}
    # the strain goes linearly to strain_target at constant temperature, in duration_s or
    # at strain_rate_per_s
    oneOf:
      - {required: [duration_s], not: {required: [strain_rate_per_s]}}
      - {required: [strain_rate_per_s], not: {required: [duration_s]}}
    description: a strain_ramp needs exactly one of duration_s and strain_rate_per_s
  temperature_ramp:
    title: temperature_ramp segment
    description: the temperature goes linearly to temperature_target_C at rate_C_per_min
    type: object
    additionalProperties: false
    required: [kind, temperature_target_C, rate_C_per_min]
    properties:
      name: {$ref: "#/$defs/name"}
      kind: {const: temperature_ramp}
      control: {$ref: "#/$defs/control"}
      temperature_target_C: {$ref: "#/$defs/number", description: "temperature at the end of the ramp (degC)"}
      rate_C_per_min: {$ref: "#/$defs/positive", description: "heating or cooling rate (degC/min)"}
  release:
    title: release segment
    description: the axial force goes linearly to zero in duration_s (unloading)
    type: object
    additionalProperties: false
    required: [kind, duration_s]
    properties:
      name: {$ref: "#/$defs/name"}
      kind: {const: release}
      control: {const: force, description: a release ends at zero force (control force)}
      duration_s: {$ref: "#/$defs/duration", description: "time in which the force goes to zero (s)"}

  segments:
    type: array
    minItems: 1
    items: {$ref: "#/$defs/segment"}
  choices:
    type: array
    items: {type: string}
    description: modelling choices where the paper is silent (carried into the report)

  protocol:
    title: protocol
    type: object
    additionalProperties: false
    required: [initial_temperature_C, segments]
    properties:
      description: {type: string, description: "what the protocol stands for (shown in the report)"}
      initial_temperature_C: {$ref: "#/$defs/number", description: "temperature at the start (degC)"}
      segments: {$ref: "#/$defs/segments", description: "the segments, run one after the other"}
      choices: {$ref: "#/$defs/choices"}
  family:
    description: "a protocol, or a template of protocols with cases"
    title: protocol family
    type: object
    additionalProperties: false
    required: [initial_temperature_C, segments]
    properties:
      description: {type: string, description: "what the protocol stands for (shown in the report)"}
      initial_temperature_C: {$ref: "#/$defs/number", description: "temperature at the start (degC)"}
      segments: {$ref: "#/$defs/segments", description: "the segments, run one after the other"}
      choices: {$ref: "#/$defs/choices"}
      cases:
        description: "a template's cases: each names one protocol and gives the values of its \"{parameter}\" placeholders"
        type: array
        minItems: 1
        items:
          title: case
          type: object
          required: [name]
          properties:
            name: {type: string, minLength: 1, description: "name of the case's protocol (e.g. tme_120)"}
          additionalProperties: {type: [number, string], description: "the value that replaces \"{parameter}\" in this case"}
  families:
    title: protocols section
    type: object
    minProperties: 1
    additionalProperties: {$ref: "#/$defs/family"}
