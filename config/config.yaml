# gearwalk study configuration (the paper's study at full size).
# Units: SI, pressures in MPa; see README "Parameters". Write floats with a dot and a
# signed exponent (1.0e-3, 1.746e+6): YAML 1.1 reads 1e-3 as a string.

# Baseline model: values handed to every stage on top of the package defaults.
model:
  # Table 1 (published)
  k_lambda: 1746000.0
  c_lambda: 13800.0
  k_tx: 1492000.0
  c_tx: 1980.0
  K_p: 105.0
  K_I: 2000.0
  K_D: 1.0
  P_0: 1.0
  P_x: 8.3
  # Not published. Fitted by `snakemake calibrate` (results/calibration/calibration.json,
  # residuals.csv) to Table 2's x_f, sigma_max and lambda_max; rounded to 4 digits here.
  P_m: 10.5         # > 10 MPa, the DOE's largest P_x, so that k1 < k2 everywhere
  sigma_m: 0.2      # the paper says "about 0.15": a deviation (upper bound reached), see README
  tau_valve: 0.05704 # s, servo-valve lag
  N_d: 860.3        # rad/s, derivative filter pole
  # Not published, fixed (not fitted), see gearwalk.calibration:
  M_sm: 25100.0     # N*m, Table 2's maximum torque, the same in both of the paper's models
  J1: 18.25         # kg*m^2, m1 (2 l0)^2 / 12
  J2: 2.173         # kg*m^2, m2 l2^2 / 12
  J_wl: 4.22        # kg*m^2, J_w + J_t
  # Operating condition (Section 2.3)
  runway: dry
  v_0: 77.0
  sink_speed: 0.5
  t_brake: 1.0
  t_max: 90.0

# STFT criteria of Section 3 (see gearwalk.criteria)
criteria:
  window: 512
  overlap: 256
  f_low: 2.0
  f_high: 10.0
  sigma_window: 2.0

calibration:
  bounds:
    P_m: [10.5, 30.0]
    tau_valve: [0.0, 0.1]
    sigma_m: [0.1, 0.2]
    N_d: [10.0, 1000.0]
  n_scan: 300
  starts: 3
  maxiter: 120
  seed: 1

# DOE (Section 4): optimal Latin hypercube over nine parameters, per-sample simulations
doe:
  n_samples: 500
  seed: 2024
  iterations: 1000000 # phi_p annealing moves
  chunks: 4           # simulation jobs (raise on a cluster)
  ranges:
    P_0: [0.0, 2.0]
    P_x: [8.0, 10.0]
    K_p: [10.0, 2000.0]
    K_I: [0.0, 3000.0]
    K_D: [0.0, 30.0]
    k_lambda: [1571400.0, 1920600.0] # +-10 % of 1.746e+6
    c_lambda: [12420.0, 15180.0]
    k_tx: [1342800.0, 1641200.0]
    c_tx: [1782.0, 2178.0]

# Regression-based contributions (Table 3)
sensitivity:
  model: auto         # linear | quadratic | auto (quadratic when adjusted R^2 gains > 0.01)
  bootstrap: 500
  confidence: 0.95
  seed: 7

# Single-objective optimisation (Section 5.1): minimise lambda_max s.t. Eqs. 15-18
optimisation:
  references: self    # self: x_f0, A_lambda_max0, A_Mb_max0 from our baseline; paper: 488.4, 0.023, 6600
  penalty: 10.0       # exact penalty weight on the normalised constraint violations
  starts: 10          # pattern-search starts: the baseline + 9 from the screening (paper: 1)
  screen: 200         # seeded LHS evaluated in one batch; the extra starts are its best, spread out
  seed: 11
  pattern_search:
    initial_step: 0.25  # in units of each variable's range
    min_step: 1.0e-3
    max_evaluations: 400
  nelder_mead:
    max_evaluations: 200
    xatol: 1.0e-3
    fatol: 1.0e-5
  cases:
    structure_feedback:
      variables:
        K_p: [10.0, 2000.0]
        K_I: [0.0, 3000.0]
        K_D: [0.0, 30.0]
        k_lambda: [1571400.0, 1920600.0]
        c_lambda: [12420.0, 15180.0]
      start: {}
    feedback:
      variables:
        K_p: [10.0, 2000.0]
        K_I: [0.0, 3000.0]
        K_D: [0.0, 30.0]
      start: {}
    feedforward:
      variables:
        K_p: [10.0, 2000.0]
        K_I: [0.0, 3000.0]
        K_D: [0.0, 30.0]
        b: [2.0, 1000.0]
      start: {b: 1000.0}  # the baseline has a step target; b = 1000 rad/s is nearest to it

# Multi-objective optimisation (Section 5.2): NSGA-II on [x_f, lambda_max] s.t. Eqs. 16-18
nsga2:
  variables:
    K_p: [10.0, 2000.0]
    K_I: [0.0, 3000.0]
    K_D: [0.0, 30.0]
    b: [2.0, 1000.0]
  pop_size: 80
  generations: 200
  seed: 3
  init_spread: 0.1    # initial population within +-10 % of each range around the feedforward optimum
  x_f_limit: 1.25     # extra constraint x_f <= 1.25 x_f0 (not in the paper; null: none)
  t_max: 30.0         # s; a run not stopped by then is infeasible (it is far beyond x_f_limit)

# Robustness (Section 5.1.5): designs x runways x sink speeds
robustness:
  runways: [dry, wet, icy]
  sink_speeds: [0.5, 1.0, 2.0]
  figure_design: feedforward  # the design of Figs. 9 and 10
