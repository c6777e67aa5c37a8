# The ore carrier's autopilot for track control: heading control as `default` (same alarms), but the
# course reference turns at a limited rate, as a track pilot's radius-controlled turns do (ISO 11674,
# IEC 62065): the wheel-over point is planned for the rate the ship then actually turns at.
# Paper 1's course changes keep `default` (the setpoint stepped).
turn_rate:
  max_rate_deg_min: 20.0      # the planned rate of turn: radius U / r = 1.2 km at 7 m/s
  time_constant_s: 20.0
  max_accel_deg_s2: 0.01
off_heading_limit_deg: 10.0
gyro_timeout_s: 2.0
rejected_clear_s: 10.0
track:
  lookahead_m: 400.0          # Delta = 1.3 L (600 and 900 m leave 2-4x the leg error, measured)
  integral_gain_m_s: 1.75     # kappa = U/4, critically damped in the linearised loop
  turn_rate_deg_min: 20.0     # as the reference's
  wheel_over_lag_s: 30.0
track_limits:
  cross_track_limit_m: 150.0
  course_difference_limit_deg: 10.0
  wheel_over_warning_s: 60.0
  end_of_track_warning_s: 120.0
  turn_margin_s: 120.0
