# The paper's published numbers as a reference-data file: copy it, replace the values with
# your own (drop tests, flight data) and name it in the config (reference_data: my_data.yaml).
# Sections may be left out; what is absent is not compared and not fitted.
name: the paper
table2:
  x_f: {unit: m, model: 488.4, prototype: 483.1}
  sigma_max: {unit: '-', model: 0.83, prototype: 0.91}
  lambda_max: {unit: rad, model: 0.074, prototype: 0.077}
  M_b_max: {unit: N*m, model: 25100.0, prototype: 25100.0}
references: {x_f0: 488.4, A_lambda_max0: 0.023, A_Mb_max0: 6600.0}
table3:
  k_lambda: [16.67, 31.7, 12.28, 18.29, 2.53, 16.29]
  c_lambda: [11.1, 19.08, 19.41, 13.35, 18.62, 16.31]
  k_tx: [8.19, 5.41, 5.15, 4.44, 4.39, 5.52]
  c_tx: [5.91, 5.05, 4.4, 5.57, 3.43, 4.87]
  P_0: [7.94, 3.57, 6.19, 3.11, 6.44, 5.45]
  P_x: [5.03, 2.78, 3.02, 4.05, 4.63, 3.9]
  K_p: [24.04, 13.63, 12.22, 12.73, 20.32, 16.59]
  K_I: [12.75, 12.67, 25.45, 17.44, 15.05, 16.67]
  K_D: [8.37, 6.11, 11.88, 21.02, 24.59, 14.39]
optima:
  structure_feedback:
    table: 4
    x_f: 457.5
    lambda_max: 0.066
    improvement: 10.81
    variables: {K_p: 544, K_I: 2880, K_D: 5, k_lambda: 1920600, c_lambda: 15180}
  feedback:
    table: 5
    x_f: 456.9
    lambda_max: 0.073
    improvement: 1.35
    variables: {K_p: 544, K_I: 2236, K_D: 6}
  feedforward:
    table: 6
    x_f: 488.3
    lambda_max: 0.055
    improvement: 25.68
    variables: {K_p: 1056, K_I: 2117, K_D: 6, b: 64}
table7:
- [529, 2078, 6, 675, 0.0732, 456.1]
- [886, 1914, 6, 202, 0.0653, 460.7]
- [478, 2750, 5.5, 145, 0.0618, 465.1]
- [531, 872, 8.7, 114, 0.0566, 469.8]
- [799, 1513, 7, 81, 0.0559, 480.4]
- [1085, 2117, 6, 49, 0.055, 488.0]
- [853, 1177, 8, 39, 0.0546, 494.0]
- [948, 2456, 5, 28, 0.0542, 500.5]
- [912, 2530, 7, 17, 0.0539, 506.3]
