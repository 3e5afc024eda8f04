# The first study's model: Table 1 and Table B.1 as published, the PID from brake onset, a
# servo-valve lag before Eq. 12, and the four unpublished values fitted to Table 2 alone
# (identification form `first_study`). These are the package's base values: every other set
# is overrides over them.
name: table2_calibration
description: the first study's model, its unpublished values fitted to Table 2 only
base: null
values:
  controller_start: {value: brake, source: "assumed: the PID starts with the brakes (Section 2.3: 'the braking control system starts to work from 1s')"}
  sigma_m: {value: 0.2, source: "identified: form first_study (Table 2 only)"}
  P_m: {value: 10.5, source: "identified: form first_study, on its lower bound (above the DOE's largest P_x)"}
  tau_valve: {value: 0.05704, source: "identified: form first_study"}
  N_d: {value: 860.3, source: "identified: form first_study"}
  M_sm: {value: 25100.0, source: "Table 2: the maximum braking torque of both of the paper's models"}
  J1: {value: 18.25, source: "assumed: m1 (2 l0)^2 / 12, a slender rod"}
  J2: {value: 2.173, source: "assumed: m2 l2^2 / 12, a slender rod"}
  J_wl: {value: 4.22, source: "assumed: J_w + J_t"}
