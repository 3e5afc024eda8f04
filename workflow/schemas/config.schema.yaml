$schema: "https://json-schema.org/draft/2020-12/schema"
description: gearwalk study configuration
type: object
definitions:
  case:
    type: object
    properties:
      variables:
        type: object
        additionalProperties: {$ref: "#/definitions/range"}
        minProperties: 1
      start: {type: object}
      objective: {type: string}
      constraints: {type: array, items: {$ref: "#/definitions/constraint"}, minItems: 1}
    required: [variables]
    additionalProperties: false
  constraint:
    type: object
    properties:
      criterion: {type: string}
      max: {type: number, exclusiveMinimum: 0}
      of: {type: string}
    required: [criterion, max]
    additionalProperties: false
  range:
    type: array
    items: {type: number}
    minItems: 2
    maxItems: 2
  search:
    type: object
    properties:
      screen: {type: integer, minimum: 1}
      starts: {type: integer, minimum: 0}
      spread: {type: number, minimum: 0}
      max_iterations: {type: integer, minimum: 0}
      fd_step: {type: number, exclusiveMinimum: 0, maximum: 0.5}
      seed: {type: integer, minimum: 0}
      polish: {type: integer, minimum: 0}
      polish_ftol: {type: number, exclusiveMinimum: 0}
    additionalProperties: false
  pattern_search:
    type: object
    properties:
      initial_step: {type: number, exclusiveMinimum: 0, maximum: 1}
      min_step: {type: number, exclusiveMinimum: 0}
      max_evaluations: {type: integer, minimum: 1}
    additionalProperties: false
  nelder_mead:
    type: object
    properties:
      max_evaluations: {type: integer, minimum: 0}
      xatol: {type: number, exclusiveMinimum: 0}
      fatol: {type: number, exclusiveMinimum: 0}
    additionalProperties: false
properties:
  results_dir: {type: string, minLength: 1}
  reference_data:
    type: [string, "null"]
    description: YAML file of published (or measured) results to compare with; null - the paper's
  model:
    type: object
    description: "preset: a named parameter set of the package (gearwalk.sets; null - the package's base values), then parameter overrides (names of gearwalk.parameters.PARAMETERS)"
    properties:
      preset: {type: [string, "null"]}
  criteria:
    type: object
    properties:
      window: {type: integer, minimum: 8}
      overlap: {type: integer, minimum: 0}
      f_low: {type: number, minimum: 0}
      f_high: {type: number, minimum: 0}
      sigma_window: {type: number, exclusiveMinimum: 0}
    additionalProperties: false
  identification:
    type: object
    properties:
      tolerances:
        type: object
        properties:
          table2: {type: number, exclusiveMinimum: 0}
          x_f: {type: number, exclusiveMinimum: 0}
          lambda_max: {type: number, exclusiveMinimum: 0}
          spearman: {type: number, minimum: -1, maximum: 1}
          ratio: {type: number, exclusiveMinimum: 0}
        additionalProperties: false
      search: {$ref: "#/definitions/search"}
      evidence:
        type: object
        properties:
          table3:
            type: object
            properties:
              n: {type: integer, minimum: 12}
              seed: {type: integer, minimum: 0}
              regression: {enum: [linear, quadratic, auto]}
            required: [n, seed, regression]
            additionalProperties: false
          limits:
            type: object
            properties:
              b_statements: {type: integer, minimum: 0}
              b_designs: {type: integer, minimum: 0}
              c_spearman: {type: number, minimum: -1, maximum: 1}
              d_hz: {type: number, exclusiveMinimum: 0}
            required: [b_statements, b_designs, c_spearman, d_hz]
            additionalProperties: false
        required: [table3, limits]
        additionalProperties: false
      tradeoff:
        type: [object, "null"]
        properties:
          form: {type: string}
          parameter: {type: string}
          values: {type: array, minItems: 1, uniqueItems: true, items: {type: number}}
          max_iterations: {type: integer, minimum: 1}
        required: [form, parameter, values, max_iterations]
        additionalProperties: false
      forms:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
        additionalProperties:
          type: [object, "null"]
          properties:
            description: {type: string}
            targets: {enum: [all, table2]}
            options: {type: object}
            free:
              type: object
              minProperties: 1
              additionalProperties: {$ref: "#/definitions/range"}
            start: {type: object}
            secondary_weight: {type: number, minimum: 0}
            table3_weight: {type: number, minimum: 0}
            search: {$ref: "#/definitions/search"}
          required: [free]
          additionalProperties: false
      ensemble:
        type: object
        properties:
          members: {type: integer, minimum: 1}
          spread: {type: number, minimum: 0}
          refine: {type: integer, minimum: 0}
          cases: {type: array, items: {type: string}}
          optimisation:
            type: object
            properties:
              starts: {type: integer, minimum: 1}
              screen: {type: integer, minimum: 0}
              seed: {type: integer, minimum: 0}
              pattern_search: {$ref: "#/definitions/pattern_search"}
              nelder_mead: {$ref: "#/definitions/nelder_mead"}
            required: [starts, screen, seed, pattern_search, nelder_mead]
            additionalProperties: false
        required: [members, spread, refine, cases, optimisation]
        additionalProperties: false
    required: [tolerances, evidence, search, forms, ensemble]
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
        minProperties: 1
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
  gsa:
    type: object
    properties:
      n_base: {type: integer, minimum: 2}
      chunks: {type: integer, minimum: 1}
      seed: {type: integer, minimum: 0}
      resamples: {type: integer, minimum: 1}
      sobol_resamples: {type: integer, minimum: 1}
      r2_trust: {type: number, minimum: 0, maximum: 1}
    required: [n_base, chunks, seed, resamples, sobol_resamples, r2_trust]
    additionalProperties: false
  optimisation:
    type: object
    properties:
      references: {enum: [self, paper]}
      penalty: {type: number, exclusiveMinimum: 0}
      starts: {type: integer, minimum: 1}
      screen: {type: integer, minimum: 0}
      seed: {type: integer, minimum: 0}
      pattern_search: {$ref: "#/definitions/pattern_search"}
      nelder_mead: {$ref: "#/definitions/nelder_mead"}
      paper_optimiser:
        type: object
        properties:
          constraints:
            type: array
            minItems: 1
            uniqueItems: true
            items: {enum: [augmented_lagrangian, barrier]}
          max_evaluations: {type: integer, minimum: 1}
          mesh_tolerance: {type: number, exclusiveMinimum: 0}
          fminsearch_evaluations: {type: [integer, "null"], minimum: 1}
        required: [constraints, max_evaluations, mesh_tolerance]
        additionalProperties: false
      cases:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
        additionalProperties:
          oneOf: [{$ref: "#/definitions/case"}, {type: "null"}]
    required: [references, penalty, starts, screen, seed, pattern_search, nelder_mead, paper_optimiser, cases]
    additionalProperties: false
  nsga2:
    type: object
    properties:
      variables:
        type: object
        minProperties: 1
        additionalProperties: {$ref: "#/definitions/range"}
      pop_size: {type: integer, minimum: 4}
      generations: {type: integer, minimum: 1}
      seed: {type: integer, minimum: 0}
      init_spread: {type: number, exclusiveMinimum: 0, maximum: 1}
      x_f_limit: {type: [number, "null"], exclusiveMinimum: 0}
      t_max: {type: number, exclusiveMinimum: 0}
      center_case: {type: [string, "null"]}
      constraints: {type: array, items: {$ref: "#/definitions/constraint"}, minItems: 1}
    required: [variables, pop_size, generations, seed, init_spread, x_f_limit, t_max, center_case]
    additionalProperties: false
  uncertain:
    type: object
    properties:
      case: {type: string}
      runways: {type: array, minItems: 1, uniqueItems: true, items: {enum: [dry, wet, icy]}}
      sink_speeds: {type: array, minItems: 1, uniqueItems: true, items: {type: number, exclusiveMinimum: 0}}
      aggregate: {enum: [worst, mean_std]}
      k: {type: number, minimum: 0}
      t_max: {type: number, exclusiveMinimum: 0}
      starts: {type: integer, minimum: 1}
      screen: {type: integer, minimum: 0}
      pattern_search: {$ref: "#/definitions/pattern_search"}
      nelder_mead: {$ref: "#/definitions/nelder_mead"}
      nsga2:
        type: object
        properties:
          pop_size: {type: integer, minimum: 4}
          generations: {type: integer, minimum: 1}
          seed: {type: integer, minimum: 0}
          init_spread: {type: number, exclusiveMinimum: 0, maximum: 1}
        required: [pop_size, generations, seed, init_spread]
        additionalProperties: false
    required: [case, runways, sink_speeds, aggregate, k, t_max, starts, screen, pattern_search, nelder_mead, nsga2]
    additionalProperties: false
  robust:
    type: object
    properties:
      pop_size: {type: integer, minimum: 4}
      generations: {type: integer, minimum: 1}
      seed: {type: integer, minimum: 0}
      init_spread: {type: number, exclusiveMinimum: 0, maximum: 1}
      x_f_factor: {type: number, exclusiveMinimum: 0}
      t_max: {type: number, exclusiveMinimum: 0}
    required: [pop_size, generations, seed, init_spread, x_f_factor, t_max]
    additionalProperties: false
  robustness:
    type: object
    properties:
      runways: {type: array, items: {type: string}, minItems: 1}
      sink_speeds: {type: array, items: {type: number}, minItems: 1}
      figure_design: {type: string}
    required: [runways, sink_speeds, figure_design]
    additionalProperties: false
required: [model, criteria, identification, doe, sensitivity, gsa, optimisation, nsga2, robustness, robust, uncertain]
additionalProperties: false
