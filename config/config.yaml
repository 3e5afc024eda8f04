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
