# The first study's model, calibrated to Table 2 alone (form `first_study` of the
# identification), as a named alternative to the identified model of config.yaml:
#   snakemake --cores all --configfile config/table2_calibration.yaml
# Merged over config/config.yaml: every model-form option the identified model sets is
# reset here to the first study's value.
model:
  controller_start: brake
  sigma_m: 0.2
  P_m: 10.5
  tau_valve: 0.05704
  N_d: 860.3
  I_min: null
  I_max: null
  b_scale: 1.0
