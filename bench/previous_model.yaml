# The study model before the identification from all of the paper's evidence (form
# `identified`: the valve lag before Eq. 12), as overrides over the package base: the model
# bench_revisions.py compares revisions on when the newer study model uses options an older
# revision lacks (e.g. `python bench/bench_revisions.py 2c23ddd --model bench/previous_model.yaml`).
controller_start: touchdown
sigma_m: 0.15
P_m: 10.5
tau_valve: 0.04388
N_d: 1230.0
I_min: -20.0
I_max: 100.7
b_scale: 0.03097
