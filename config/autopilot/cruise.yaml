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
wave_filter:                    # the wave filter the autopilot steers through when it reads instruments (ship_autopilot.heading_filter)
  nomoto_gain_1_s: 0.059          # identified from a 10/10 zigzag at 23 kn: scripts/identify.py --vessel cruise_ship --order 1
  nomoto_time_constant_s: 25.6    # (K = 0.05895 +- 0.0003 1/s, T = 25.6 +- 0.5 s, fit 94.5 %)
  wave_damping: 0.1               # Fossen (2011) ch. 11: 0.05-0.2
  wave_heading_std_deg: 0.05      # our choice: a few times the wave-frequency yaw of sea state 5 (0.013 deg, docs/sensors.md)
  yaw_acceleration_noise_deg_s1_5: 0.001 # our choice: measured in sea state 5 against 0.0003-0.01 (docs/sensors.md)
  offset_walk_deg_per_sqrt_s: 0.01
  peak_period_s: null             # the run's sea at encounter (calm water: no wave model)
