$schema: "https://json-schema.org/draft/2020-12/schema"
title: tolerance checks
description: >-
  tests/tolerances.yaml, read by smpvisco.analysis.checks.tolerances.load_checks: each checked
  metric, where its value is read, what it is checked against and why that tolerance.
type: object
additionalProperties: false
required: [checks]
properties:
  checks:
    type: array
    minItems: 1
    items:
      title: check
      type: object
      additionalProperties: false
      required: [name, file, key, kind, source, target, tolerance, mode, why]
      properties:
        name: {type: string, minLength: 1}
        file: {type: string, minLength: 1, description: a metrics.json file, relative to the workflow directory}
        key: {type: string, minLength: 1, description: dotted key into that file}
        kind:
          enum: [correctness, stability, target]
          description: "correctness: against an analytic answer or the truth; stability: against an earlier run; target: a performance or accuracy goal"
        source: {type: string, minLength: 1}
        target: {type: number}
        tolerance: {type: number, minimum: 0}
        mode:
          enum: [abs, rel, max, min]
          description: "abs |v - t| <= tol; rel |v - t| <= tol |t|; max v <= t; min v >= t"
        why: {type: string, minLength: 1}
        stage: {enum: [identification, strips, membrane, uncertainty], default: identification}
        configurations: {type: array, items: {type: string}, minItems: 1, description: the report.configuration values the check applies to (all when absent)}
        not_applicable_when:
          title: not-applicable condition
          description: the check is not applicable when the value at key of file equals `equals` (or is one of a list)
          type: object
          additionalProperties: false
          required: [file, key, equals, reason]
          properties:
            file: {type: string, minLength: 1}
            key: {type: string, minLength: 1}
            equals: {}
            reason: {type: string, minLength: 1}
