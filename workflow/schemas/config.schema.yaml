$schema: "https://json-schema.org/draft/2020-12/schema"
description: gearwalk study configuration
type: object
definitions:
  range:
    type: array
    items: {type: number}
    minItems: 2
    maxItems: 2
properties:
  model:
    type: object
    description: parameter overrides (names of gearwalk.parameters.PARAMETERS)
  criteria:
    type: object
    properties:
      window: {type: integer, minimum: 8}
      overlap: {type: integer, minimum: 0}
      f_low: {type: number, minimum: 0}
      f_high: {type: number, minimum: 0}
      sigma_window: {type: number, exclusiveMinimum: 0}
    additionalProperties: false
  calibration:
    type: object
    properties:
      bounds:
        type: object
        additionalProperties: {$ref: "#/definitions/range"}
      n_scan: {type: integer, minimum: 1}
      starts: {type: integer, minimum: 1}
      maxiter: {type: integer, minimum: 1}
      seed: {type: integer, minimum: 0}
    additionalProperties: false
  doe:
    type: object
    properties:
      n_samples: {type: integer, minimum: 2}
      seed: {type: integer, minimum: 0}
      iterations: {type: integer, minimum: 0}
      chunks: {type: integer, minimum: 1}
      ranges:
        type: object
        additionalProperties: {$ref: "#/definitions/range"}
    required: [n_samples, seed, iterations, chunks, ranges]
    additionalProperties: false
  sensitivity:
    type: object
    properties:
      model: {enum: [auto, linear, quadratic]}
      bootstrap: {type: integer, minimum: 0}
      confidence: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      seed: {type: integer, minimum: 0}
    required: [model, bootstrap, confidence, seed]
    additionalProperties: false
required: [model, criteria, calibration, doe, sensitivity]
