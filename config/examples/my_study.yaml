# A study of your own: merged over config/config.yaml (after my_aircraft.yaml). A case or an
# identification form set to null is removed.
results_dir: results_my_aircraft   # keeps the paper's results/ untouched
reference_data: config/examples/my_reference.yaml
identification:
  tradeoff: null                   # no trade-off of the paper's Table 3 against a drop test
  forms:                           # identify only the study's form, against the drop test
    first_study: null
    first_study_all: null
    touchdown_scaled: null
    identified: null
    torque_lag_brake: null
    both_lags: null
    no_hysteresis: null
  ensemble:
    cases: [quiet_gear]
optimisation:
  cases:
    structure_feedback: null
    feedback: null
    feedforward: null
    quiet_gear:                    # minimise the gear walk after the first peak
      variables: {K_p: [10.0, 2000.0], K_D: [0.0, 30.0]}
      objective: A_lambda
      constraints:
        - {criterion: x_f, max: 1.05, of: x_f}   # stop within 105 % of the baseline's distance
nsga2:
  center_case: null                # NSGA-II starts around the middle of its ranges
robustness:
  figure_design: quiet_gear
uncertain:
  case: quiet_gear                 # the uncertainty-robust design of the own case
