$schema: "https://json-schema.org/draft/2020-12/schema"
title: truth file
description: >-
  Truth of a synthetic specimen (data/reference/*.yaml, read by
  smpvisco.synthetic.truth_file.load_truth). Units: MPa, s, degC. What a schema cannot say is
  checked in load_truth: process weights add up to 1, the sampling ends at record_length_s,
  the shift function is finite at every visited temperature, and there is a shift law either
  for the specimen (shift) or for every process (processes[i].shift: a thermorheologically
  complex truth), not both.
type: object
additionalProperties: false
required: [specimen, T_ref_C, E_inf_MPa, E_neq_total_MPa, processes, nu_r, nu_g, protocol, noise, seed]
$defs:
  positive: {type: number, exclusiveMinimum: 0}
  nonnegative: {type: number, minimum: 0}
  shift:
    title: shift function
    description: a shift function (kind polynomial, wlf, arrhenius or piecewise)
    type: object
    discriminator: {propertyName: kind}
    oneOf:
      - title: polynomial shift
        type: object
        additionalProperties: false
        required: [kind, coefficients]
        properties:
          kind: {const: polynomial}
          coefficients: {type: array, items: {type: number}, minItems: 1, description: "log10 a(T), T in degC, highest power first"}
      - title: wlf shift
        type: object
        additionalProperties: false
        required: [kind, C1, C2, T_ref]
        properties:
          kind: {const: wlf}
          C1: {type: number}
          C2: {type: number}
          T_ref: {type: number}
      - title: arrhenius shift
        type: object
        additionalProperties: false
        required: [kind, Ea, T_ref]
        properties:
          kind: {const: arrhenius}
          Ea: {type: number, description: "activation energy, J/mol"}
          T_ref: {type: number, exclusiveMinimum: -273.15}
      - title: piecewise shift
        type: object
        additionalProperties: false
        required: [kind, T_g, Ea, C1, C2, T_ref]
        properties:
          kind: {const: piecewise}
          T_g: {type: number, exclusiveMinimum: -273.15, description: "transition temperature, degC: Arrhenius below, WLF above, continuous there"}
          Ea: {type: number, description: "activation energy below T_g, J/mol"}
          C1: {type: number, description: "WLF C1 above T_g, about T_g"}
          C2: {type: number, exclusiveMinimum: 0, description: "WLF C2 above T_g, K"}
          T_ref: {type: number, exclusiveMinimum: -273.15}
properties:
  specimen: {type: string, minLength: 1}
  description: {type: string}
  T_ref_C: {type: number}
  shift: {$ref: "#/$defs/shift", description: "the shift law of every process (absent when each process has its own)"}
  E_inf_MPa: {$ref: "#/$defs/positive"}
  E_neq_total_MPa: {$ref: "#/$defs/positive"}
  processes:
    type: array
    minItems: 1
    items:
      title: process
      type: object
      additionalProperties: false
      required: [center_log10_tau, width_decades, weight]
      properties:
        name: {type: string}
        center_log10_tau: {type: number}
        width_decades: {$ref: "#/$defs/positive", description: standard deviation of the normal density in log10 tau}
        weight: {$ref: "#/$defs/positive", description: fraction of E_neq_total (the weights add up to 1)}
        shift: {$ref: "#/$defs/shift", description: "the process's own shift law (every process one, the specimen none: thermorheologically complex)"}
  nu_r: {type: number, exclusiveMinimum: -1, maximum: 0.5}
  nu_g: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 0.5}
  protocol:
    title: protocol
    type: object
    additionalProperties: false
    required: [relaxation, temperature_sweep]
    properties:
      relaxation:
        title: relaxation protocol
        type: object
        additionalProperties: false
        required: [width_mm, thickness_mm, temperatures, strain_step_percent, rise_time_s, record_length_s, sampling, units]
        properties:
          length_mm: {$ref: "#/$defs/positive"}
          width_mm: {$ref: "#/$defs/positive"}
          thickness_mm: {$ref: "#/$defs/positive"}
          temperatures: {type: array, items: {type: number}, minItems: 1, description: set points in test order (degC)}
          strain_step_percent: {$ref: "#/$defs/positive"}
          rise_time_s: {$ref: "#/$defs/nonnegative"}
          record_length_s: {$ref: "#/$defs/positive"}
          sampling:
            type: array
            minItems: 1
            items:
              title: sampling stage
              type: object
              additionalProperties: false
              required: [interval_s, until_s]
              properties:
                interval_s: {$ref: "#/$defs/positive"}
                until_s: {$ref: "#/$defs/positive"}
          units:
            title: units
            type: object
            additionalProperties: false
            required: [time, temperature, strain, stress]
            properties:
              time: {enum: [s, min]}
              temperature: {enum: [degC, K]}
              strain: {enum: ["%", "-"]}
              stress: {enum: [Pa, kPa, MPa, GPa]}
      temperature_sweep:
        title: temperature sweep
        type: object
        additionalProperties: false
        required: [T_start_C, T_end_C, heating_rate_C_per_min, frequency_Hz, strain_amplitude_percent, sample_interval_s]
        properties:
          T_start_C: {type: number}
          T_end_C: {type: number}
          heating_rate_C_per_min: {$ref: "#/$defs/positive"}
          frequency_Hz: {$ref: "#/$defs/positive"}
          strain_amplitude_percent: {$ref: "#/$defs/positive"}
          sample_interval_s: {$ref: "#/$defs/positive"}
  noise:
    title: noise model
    type: object
    additionalProperties: false
    required: [force_sd_N, stress_relative_sd, temperature_sd_C, sweep_modulus_relative_sd, sweep_temperature_sd_C]
    properties:
      force_sd_N: {$ref: "#/$defs/nonnegative"}
      stress_relative_sd: {$ref: "#/$defs/nonnegative"}
      temperature_sd_C: {$ref: "#/$defs/nonnegative"}
      sweep_modulus_relative_sd: {$ref: "#/$defs/nonnegative"}
      sweep_temperature_sd_C: {$ref: "#/$defs/nonnegative"}
  seed: {type: integer, minimum: 0}
