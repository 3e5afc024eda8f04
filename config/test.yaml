# Small study for CI and tests: merged over config.yaml with --configfile config/test.yaml.
results_dir: results_test   # keeps the paper study's results/ untouched
identification:
  search: {screen: 6, starts: 1, max_iterations: 2, polish: 1}
  evidence:
    table3: {n: 24, seed: 3, regression: linear}
  tradeoff: {values: [100.0, 20.0], max_iterations: 1}
  ensemble:
    members: 2
    refine: 1
    optimisation:
      starts: 1
      screen: 4
      seed: 11
      pattern_search: {initial_step: 0.25, min_step: 0.1, max_evaluations: 8}
      nelder_mead: {max_evaluations: 2}
doe:
  n_samples: 40
  seed: 2024
  iterations: 20000
  chunks: 2
sensitivity:
  model: linear
  bootstrap: 50
  confidence: 0.9
  seed: 7
gsa:
  n_base: 8
  chunks: 2
  resamples: 10
  sobol_resamples: 10
optimisation:
  starts: 2
  screen: 8
  pattern_search:
    initial_step: 0.25
    min_step: 0.05
    max_evaluations: 20
  nelder_mead:
    max_evaluations: 6
  paper_optimiser:
    constraints: [barrier]
    max_evaluations: 10
    mesh_tolerance: 1.0e-2
    fminsearch_evaluations: 4
nsga2:
  pop_size: 8
  generations: 3
robustness:
  runways: [dry, wet]
  sink_speeds: [0.5, 2.0]
robust:
  pop_size: 6
  generations: 2
uncertain:
  starts: 1
  screen: 0
  runways: [dry]
  sink_speeds: [0.5]
  pattern_search: {initial_step: 0.25, min_step: 0.2, max_evaluations: 6}
  nelder_mead: {max_evaluations: 2}
  nsga2: {pop_size: 4, generations: 2}
