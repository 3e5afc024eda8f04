name: identified
description: 'the study''s model: identification form torque_lag (the PID output is Eq. 12''s pressure,
  the lag acts on the torque after it (Section 2.2: ''the output of the PID controller is the braking
  pressure P_b acting on the brake mechanism''); PID from touchdown); groups met: A'
base: table2_calibration
values:
  controller_start:
    value: touchdown
    source: 'fixed in form torque_lag: the PID output is Eq. 12''s pressure, the lag acts on the torque
      after it (Section 2.2: ''the output of the PID controller is the braking pressure P_b acting on
      the brake mechanism''); PID from touchdown'
  lag:
    value: torque
    source: 'fixed in form torque_lag: the PID output is Eq. 12''s pressure, the lag acts on the torque
      after it (Section 2.2: ''the output of the PID controller is the braking pressure P_b acting on
      the brake mechanism''); PID from touchdown'
  sigma_m:
    value: 0.15
    source: 'fixed in form torque_lag: the PID output is Eq. 12''s pressure, the lag acts on the torque
      after it (Section 2.2: ''the output of the PID controller is the braking pressure P_b acting on
      the brake mechanism''); PID from touchdown'
  I_max:
    value: 115.863
    source: 'identified: form torque_lag, stage identify, against the paper: 28/28 targets, J 0.133, groups
      met A'
  I_min:
    value: -17.4609
    source: 'identified: form torque_lag, stage identify, against the paper: 28/28 targets, J 0.133, groups
      met A'
  N_d:
    value: 2714.84
    source: 'identified: form torque_lag, stage identify, against the paper: 28/28 targets, J 0.133, groups
      met A'
  P_m:
    value: 15.4065
    source: 'identified: form torque_lag, stage identify, against the paper: 28/28 targets, J 0.133, groups
      met A'
  b_scale:
    value: 0.0307858
    source: 'identified: form torque_lag, stage identify, against the paper: 28/28 targets, J 0.133, groups
      met A'
  tau_torque:
    value: 0.0477143
    source: 'identified: form torque_lag, stage identify, against the paper: 28/28 targets, J 0.133, groups
      met A'
