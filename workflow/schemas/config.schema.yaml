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
required: [model, criteria, calibration]
