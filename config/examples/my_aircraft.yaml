# A made-up aircraft (a heavier regional jet's main gear), as a parameter file: it works with
#   python -m gearwalk simulate --params config/examples/my_aircraft.yaml
# and, merged over config/config.yaml, as the study's baseline:
#   snakemake --cores all --configfile config/examples/my_aircraft.yaml config/examples/my_study.yaml
# Names and units: python -m gearwalk params. Unlisted parameters keep the study's values.
model:
  M: 9500.0          # kg, equivalent fuselage mass on this gear
  m1: 131.0          # kg, outer cylinder
  m2: 64.0           # kg, piston rod
  m_w: 118.0         # kg, braked wheel
  k_lambda: 2.05e+6  # N*m/rad, strut fore-aft stiffness
  c_lambda: 15500.0  # N*m*s/rad
  k_t: 2.9e+6        # N/m, tyre vertical stiffness
  v_0: 72.0          # m/s, touchdown speed
  sink_speed: 0.8    # m/s
