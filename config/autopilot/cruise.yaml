# The cruise ship's autopilot: turns at a limited rate of turn (ISO 11674 heading control), so a
# course change does not throw the pods hard over and ring the ship's 21.5 s roll resonance.
turn_rate:
  max_rate_deg_min: 20.0      # 0.33 deg/s: a 30 deg change still rises (10-90 %) in ~80 s
  time_constant_s: 20.0       # final approach to the new course
  max_accel_deg_s2: 0.01      # the rate of turn ramps up (33 s to 20 deg/min): no kick of the pods at the start of a turn,
                              # which rang the 21.5 s roll resonance (roll RMS -20 % measured with the autopilot alone)
off_heading_limit_deg: 10.0
gyro_timeout_s: 2.0
rejected_clear_s: 10.0
