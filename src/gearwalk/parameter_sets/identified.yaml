# The study's model: the form chosen by `snakemake identify` (results/identification/
# ranking.csv), its values written by the stage to results/identification/parameter_set.yaml
# and adopted here with `python -m gearwalk adopt-set`. gearwalk.simulate() uses it.
name: identified
description: the study's model (identification form `identified`, fitted to the 28 published targets)
base: table2_calibration
values:
  controller_start: {value: touchdown, source: "identified: form identified (the PID runs from t = 0, output gated until t_brake: Eq. 20's t < 1 line)"}
  sigma_m: {value: 0.15, source: "Section 2.2: 'the slip rate is about 0.15 corresponding to the optimal slip rate'"}
  P_m: {value: 10.5, source: "identified: form identified, on its lower bound"}
  tau_valve: {value: 0.04388, source: "identified: form identified"}
  N_d: {value: 1230.0, source: "identified: form identified (weakly determined: 1000-2100 fit about equally)"}
  I_min: {value: -20.0, source: "identified: form identified, on its lower bound"}
  I_max: {value: 100.7, source: "identified: form identified"}
  b_scale: {value: 0.03097, source: "identified: form identified (Section 5.1.4: the slip rises slowly from 1 s to 2.5 s for b = 64)"}
