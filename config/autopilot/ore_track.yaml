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
wave_filter:                  # the wave filter the autopilot steers through when it reads instruments (ship_autopilot.heading_filter)
  nomoto_gain_1_s: 0.05787      # K = 2.48 / (L/U = 42.857 s): Table 2 (config/vessels/ore_carrier.yaml)
  nomoto_time_constant_s: 275.6 # T = T1 + T2 - T3 = 6.43 L/U (Table 2)
  wave_damping: 0.1             # Fossen (2011) ch. 11: 0.05-0.2
  wave_heading_std_deg: 0.05    # our choice: a few times the wave-frequency yaw of sea state 5 (0.013 deg, docs/sensors.md)
  yaw_acceleration_noise_deg_s1_5: 0.0032 # paper 1's r_d (0.01 deg/s, 20 s) as a yaw-rate walk: sigma sqrt(2 / tau)
  offset_walk_deg_per_sqrt_s: 0.01
  peak_period_s: null           # the run's sea at encounter (calm water: no wave model)
