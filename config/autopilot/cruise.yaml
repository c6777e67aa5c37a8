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
track:                          # track control (a route on /bridge/route or in a scenario): Fossen's ILOS
  lookahead_m: 600.0            # Delta ~ 2.5 L; 400 m limit-cycled with the rate-limited reference, 900 m is slower
  integral_gain_m_s: 1.48       # kappa = U/8 at 23 kn (U/4 is critically damped in the linearised loop)
  turn_rate_deg_min: 20.0       # the reference's rate of turn: R = U / r = 2.0 km at 23 kn
  wheel_over_lag_s: 30.0        # the reference's ramp (33 s to 20 deg/min) and the ship's own lag
track_limits:
  cross_track_limit_m: 150.0
  course_difference_limit_deg: 10.0
  wheel_over_warning_s: 60.0
  end_of_track_warning_s: 120.0
  turn_margin_s: 120.0
