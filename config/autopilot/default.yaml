# Autopilot supervision (alarms and watchdog), modelled on IMO A.342(IX) / MSC.64(67) and ISO 11674.
off_heading_limit_deg: 10.0   # off-heading alarm threshold (commercial units: 5-30 deg)
gyro_timeout_s: 2.0           # sim s without a valid gyro state: alarm and rudder to midships
rejected_clear_s: 10.0        # sim s without a rejected input before that alarm clears
turn_rate: null               # null: the setpoint is stepped, as in paper 1 (eq. 4)
track:                        # track control (a route on /bridge/route): Fossen's ILOS; tracks steer better with
  lookahead_m: 400.0          # config/autopilot/ore_track (a rate-limited reference the turns are planned for)
  integral_gain_m_s: 1.75     # kappa = U/4 at 7 m/s
  turn_rate_deg_min: 30.0     # the stepped setpoint turns the ship at up to 33 deg/min (measured, 40-90 deg turns)
  wheel_over_lag_s: 30.0
track_limits:
  cross_track_limit_m: 150.0  # IEC 62065 leaves the limit to the user; 150 m, as for the cruise ship
wave_filter:                  # the wave filter the autopilot steers through when it reads instruments (ship_autopilot.heading_filter)
  nomoto_gain_1_s: 0.05787      # K = 2.48 / (L/U = 42.857 s): Table 2 (config/vessels/ore_carrier.yaml)
  nomoto_time_constant_s: 275.6 # T = T1 + T2 - T3 = 6.43 L/U (Table 2)
  wave_damping: 0.1             # Fossen (2011) ch. 11: 0.05-0.2
  wave_heading_std_deg: 0.05    # our choice: a few times the wave-frequency yaw of sea state 5 (0.013 deg, docs/sensors.md)
  yaw_acceleration_noise_deg_s1_5: 0.0032 # paper 1's r_d (0.01 deg/s, 20 s) as a yaw-rate walk: sigma sqrt(2 / tau)
  offset_walk_deg_per_sqrt_s: 0.01
  peak_period_s: null           # the run's sea at encounter (calm water: no wave model)
