# Your own results to compare with and to identify the unpublished parts against: here a
# made-up drop-test record of the baseline landing (Table 2's quantities only). The layout
# is config/reference_template.yaml's; sections left out are not compared or fitted.
name: drop test (made up)
table2:
  x_f: {unit: m, model: 415.0}
  sigma_max: {unit: '-', model: 0.80}
  lambda_max: {unit: rad, model: 0.076}
  M_b_max: {unit: N*m, model: 33000.0}
