# Small study for CI and tests: merged over config.yaml with --configfile config/test.yaml.
calibration:
  bounds:
    P_m: [10.5, 30.0]
    tau_valve: [0.0, 0.1]
    sigma_m: [0.1, 0.2]
    N_d: [10.0, 1000.0]
  n_scan: 16
  starts: 1
  maxiter: 10
  seed: 1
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
optimisation:
  starts: 2
  screen: 8
  pattern_search:
    initial_step: 0.25
    min_step: 0.05
    max_evaluations: 20
  nelder_mead:
    max_evaluations: 6
nsga2:
  pop_size: 8
  generations: 3
robustness:
  runways: [dry, wet]
  sink_speeds: [0.5, 2.0]
