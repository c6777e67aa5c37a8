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
