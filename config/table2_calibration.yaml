# The first study's model, calibrated to Table 2 alone (form `first_study` of the
# identification; the package's parameter set `table2_calibration`), as an alternative to the
# identified model of config.yaml:
#   snakemake --cores all --configfile config/table2_calibration.yaml
results_dir: results_table2_calibration
model:
  preset: table2_calibration
