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
  # the brake sized for this aircraft: its torque limit scaled with the load on the wheel
  # (25.1 kN m for the paper's 7.3 t: 9.8 t need about 34 kN m), so that the anti-skid
  # regulates the slip rather than the brake sitting at its limit for the whole roll (with
  # the paper's brake it does: python -m gearwalk simulate --params ... --set M_sm=25100
  # prints torque_limited 0.94)
  M_sm: 34000.0      # N*m, maximum brake torque
