# gearwalk study configuration (the paper's study at full size).
# Units: SI, pressures in MPa; every parameter with its unit and allowed range:
# docs/parameters.md (or python -m gearwalk params). Write floats with a dot and a
# signed exponent (1.0e-3, 1.746e+6): YAML 1.1 reads 1e-3 as a string.

results_dir: results  # every output goes under this folder (a trial config has its own)
reference_data: null  # null: the paper's published numbers (gearwalk.paper); or a YAML file of
                      # your own (layout: config/reference_template.yaml), for "ours vs theirs"

# Baseline model: a named parameter set of the package (python -m gearwalk params --model NAME
# lists one, with the source of every value), then overrides. `identified` is the form chosen
# by `snakemake identify` (results/identification/ranking.csv), adopted into the package
# (src/gearwalk/parameter_sets/identified.yaml), so that gearwalk.simulate(), this study and
# its report share one baseline.
model:
  preset: identified
  # Table 1 (published; the same as the set's, written here as the study's design variables)
  k_lambda: 1746000.0
  c_lambda: 13800.0
  k_tx: 1492000.0
  c_tx: 1980.0
  K_p: 105.0
  K_I: 2000.0
  K_D: 1.0
  P_0: 1.0
  P_x: 8.3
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

# Identification: the unpublished parts and the model-form options, fitted to the paper's
# evidence and scored on four groups of it, each reported on its own
# (docs/identification.md): A, the 28 design -> response targets of Tables 2 and 4-7 and the Table 7
# trend; B, the 50 statements (Section 3.3's references, Section 5.1.4's amplitudes, every
# published design feasible); C, Table 3 (contributions from a reduced Latin hypercube on the
# candidate, per-column Spearman against the paper's); D, Fig. 6 (the baseline's dominant
# frequencies). Each form is its options (over the package base, the first study's model)
# and its free values with physically argued bounds:
#   P_m [10.5, 30] MPa: above the DOE's largest P_x (10 MPa, so that k1 < k2), at most
#     about 1.5x a 20.7 MPa (3000 psi) aircraft hydraulic supply;
#   sigma_m [0.05, 0.2]: the rising side and peak region of Eq. 11 (dry peak 0.117, the
#     paper: "about 0.15");
#   tau_valve, tau_torque [0, 0.1] s: servo valve and brake line, the brake's torque build-up:
#     tens of ms;
#   N_d [10, 3000] rad/s: derivative filter below the 3142 rad/s Nyquist rate of 1 kHz;
#   I_min [-20, 0], I_max [10, 300] MPa: integrator limits of a PID block;
#   b_scale [0.01, 1]: 1 is Eq. 20 as printed; Section 5.1.4 ("the slip rate rises
#     slowly from 1 s to 2.5 s" for b = 64) implies b_scale b of 2-4 rad/s, 0.03-0.06.
identification:
  tolerances: {table2: 0.05, x_f: 0.05, lambda_max: 0.10, spearman: 0.9, ratio: 0.05}
  evidence:           # groups C and D, and what meeting B, C and D asks
    table3: {n: 120, seed: 3, regression: linear}
    limits: {b_statements: 47, b_designs: 11, c_spearman: 0.6, d_hz: 2.0}
  tradeoff:           # group A against C: the form's wind-up depth fixed, the rest refitted
    form: torque_lag
    parameter: I_max
    values: [150.0, 80.0, 50.0, 30.0, 20.0, 10.0]
    max_iterations: 6
  search:             # per form; a form may override any of these under `search:`
    screen: 150       # Latin-hypercube points (13 runs each)
    starts: 3         # least-squares refinements from the best, spread-out points
    spread: 0.2
    max_iterations: 12
    fd_step: 1.0e-2
    seed: 1
    polish: 6         # least-squares iterations from the best end, at half the step, until J
    polish_ftol: 1.0e-3  # changes by less than this fraction
  forms:
    first_study:
      description: the first study's model (PID from brake onset, valve lag), fitted to Table 2 only
      targets: table2
      options: {}
      free: {P_m: [10.5, 30.0], tau_valve: [0.0, 0.1], sigma_m: [0.1, 0.2], N_d: [10.0, 1000.0]}
    first_study_all:
      description: the first study's model fitted to all 28 targets
      options: {}
      free: {P_m: [10.5, 30.0], tau_valve: [0.0, 0.1], sigma_m: [0.05, 0.2], N_d: [10.0, 3000.0]}
    touchdown_scaled:
      description: PID from touchdown (output gated until t_brake), integrator limits, Eq. 20's time scale and sigma_m free
      options: {controller_start: touchdown}
      free: {P_m: [10.5, 30.0], tau_valve: [0.0, 0.1], sigma_m: [0.05, 0.2], N_d: [10.0, 3000.0],
             I_min: [-20.0, 0.0], I_max: [10.0, 300.0], b_scale: [0.01, 1.0]}
    identified:
      description: as touchdown_scaled with sigma_m at the paper's 0.15; the valve lag before Eq. 12 (the previous study model)
      options: {controller_start: touchdown, sigma_m: 0.15}
      free: {P_m: [10.5, 30.0], tau_valve: [0.0, 0.1], N_d: [10.0, 3000.0],
             I_min: [-20.0, 0.0], I_max: [10.0, 300.0], b_scale: [0.01, 1.0]}
      start: {P_m: 10.5, tau_valve: 0.04388, N_d: 1230.0, I_min: -20.0, I_max: 100.7,
              b_scale: 0.03097}   # the previous study model's values (a warm start)
    torque_lag:
      description: "the PID output is Eq. 12's pressure, the lag acts on the torque after it (Section 2.2: 'the output of the PID controller is the braking pressure P_b acting on the brake mechanism'); PID from touchdown"
      options: {controller_start: touchdown, sigma_m: 0.15, lag: torque}
      free: {P_m: [10.5, 30.0], tau_torque: [0.0, 0.1], N_d: [10.0, 3000.0],
             I_min: [-20.0, 0.0], I_max: [10.0, 300.0], b_scale: [0.01, 1.0]}
      start: {P_m: 15.49, tau_torque: 0.04812, N_d: 2728.0, I_min: -17.45, I_max: 116.1,
              b_scale: 0.02937}   # the lead's values (identification-leads)
      secondary_weight: 0.1
    torque_lag_brake:
      description: as torque_lag with the PID from brake onset (no wind-up before t_brake)
      options: {controller_start: brake, sigma_m: 0.15, lag: torque}
      free: {P_m: [10.5, 30.0], tau_torque: [0.0, 0.1], N_d: [10.0, 3000.0], b_scale: [0.01, 1.0]}
      secondary_weight: 0.1
    both_lags:
      description: the valve lag before Eq. 12 and the torque lag after it, two time constants; PID from touchdown
      options: {controller_start: touchdown, sigma_m: 0.15, lag: both}
      free: {P_m: [10.5, 30.0], tau_valve: [0.0, 0.1], tau_torque: [0.0, 0.1],
             N_d: [10.0, 3000.0], I_min: [-20.0, 0.0], I_max: [10.0, 300.0],
             b_scale: [0.01, 1.0]}
      secondary_weight: 0.1
    no_hysteresis:
      description: "diagnostic: torque_lag without the play hysteresis of Eq. 12"
      options: {controller_start: touchdown, sigma_m: 0.15, lag: torque, brake_hysteresis: none}
      free: {P_m: [10.5, 30.0], tau_torque: [0.0, 0.1], N_d: [10.0, 3000.0],
             I_min: [-20.0, 0.0], I_max: [10.0, 300.0], b_scale: [0.01, 1.0]}
      secondary_weight: 0.1
  ensemble:           # admissible calibrations (every target met), spread out
    members: 6
    spread: 0.1       # smallest distance between members of one form (unit cube)
    refine: 2         # more refinements of each admissible form, from further screened points
    cases: [feedback, feedforward]
    optimisation:     # a reduced budget of the single-objective search
      starts: 2
      screen: 30
      seed: 11
      pattern_search: {initial_step: 0.25, min_step: 1.0e-2, max_evaluations: 80}
      nelder_mead: {max_evaluations: 30, xatol: 1.0e-3, fatol: 1.0e-5}

# DOE (Section 4): optimal Latin hypercube over nine parameters, per-sample simulations
doe:
  n_samples: 500
  seed: 2024
  iterations: 1000000 # phi_p annealing moves
  chunks: 2           # simulation jobs, one per core here (the SLURM profile has 25)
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

# Global-sensitivity cross-check (SALib): delta and RBD-FAST on the DOE samples (no extra runs);
# Sobol' S1/ST from a Saltelli design of n_base * (9 + 2) runs, simulated in `chunks` jobs
gsa:
  n_base: 512         # a power of two; 5632 runs, about 20 s on 2 cores
  chunks: 2
  seed: 13
  resamples: 30       # bootstrap resamples of delta and RBD-FAST (delta's KDE: ~0.25 s each)
  sobol_resamples: 100
  r2_trust: 0.7       # below this R^2 the regression's shares are marked untrusted

# Single-objective optimisation (Section 5.1): minimise lambda_max s.t. Eqs. 15-18.
# Any case name; per case `objective` (a criterion, default lambda_max) and `constraints`
# (default Eqs. 15-18), each {criterion, max, of}: criterion <= max * (baseline's `of`), or
# {criterion, max}: an absolute limit. Each case is a target: snakemake optimise_<case>.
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
  paper_optimiser:   # the paper's search beside ours: MATLAB's patternsearch, then fminsearch
    constraints: [augmented_lagrangian, barrier]   # its two readings of Eqs. 15-18
    max_evaluations: 600
    mesh_tolerance: 1.0e-6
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
  center_case: feedforward  # the case whose optimum the initial population surrounds (null: mid-range)

# Robustness (Section 5.1.5): designs x runways x sink speeds
robustness:
  runways: [dry, wet, icy]
  sink_speeds: [0.5, 1.0, 2.0]
  figure_design: feedforward  # the design of Figs. 9 and 10

# Robust design (beyond the paper): NSGA-II over nsga2's variables, every candidate simulated on
# every runway x sink speed above; minimise [worst-case lambda_max, x_f on the nominal
# condition] subject to x_f <= x_f_factor * the baseline's on every condition and Eqs. 16-18 on
# the nominal one. Sized to about 40 s on 2 cores (pop_size * generations * 9 runs; the wet
# and icy ones take 2-4 times a dry run's time).
robust:
  pop_size: 20
  generations: 30
  seed: 5
  init_spread: 0.2    # initial population within +-20 % of each range around the nominal pick
  x_f_factor: 1.0
  t_max: 60.0         # s; icy runways take about 25 s

# Design under model uncertainty (beyond the paper): the case's variables optimised over every
# admissible calibration of the identification's ensemble (and the study model) x the
# conditions below; objective the worst case of lambda_max over them (or mean + k std),
# feasible only if Eqs. 15-18 hold on every member (each against its own baseline). A
# single-objective search from the case's nominal optimum, then a small NSGA-II on
# [objective, worst x_f on the nominal condition]; about 90 s on 2 cores.
uncertain:
  case: feedforward
  runways: [dry, wet, icy]
  sink_speeds: [0.5, 2.0]
  aggregate: worst    # worst | mean_std
  k: 2.0              # the multiple of the standard deviation for mean_std
  t_max: 60.0
  starts: 3           # pattern searches: the nominal optimum and the best spread-out screened points
  screen: 24
  pattern_search: {initial_step: 0.1, min_step: 1.0e-2, max_evaluations: 50}
  nelder_mead: {max_evaluations: 20, xatol: 1.0e-3, fatol: 1.0e-5}
  nsga2: {pop_size: 12, generations: 8, seed: 7, init_spread: 0.2}
