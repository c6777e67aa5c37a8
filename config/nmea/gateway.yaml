# The NMEA 0183 gateway (bringup --nmea): output rates in sim time, input limits. The rates are those of the
# instruments the sentences stand for; every period is a whole number of the vessel's 0.1 s control periods.
heading_period_s: 0.1        # HDT, THS, ROT: a gyro compass's 10 Hz
rudder_period_s: 0.2         # RSA, and XDR of the fins and pods: a rudder angle indicator's 5 Hz
attitude_period_s: 0.2       # XDR roll and pitch: a heel and trim sensor's 5 Hz
position_period_s: 1.0       # ZDA, GGA, RMC, VTG: a GNSS receiver's 1 Hz
water_speed_period_s: 1.0    # VHW: a speed log's 1 Hz
autopilot_period_s: 1.0      # HTD: the autopilot's state, 1 Hz
alarm_repeat_s: 30.0         # ALR of the active alarms repeated (a change goes out at once)
order_interval_s: 1.0        # wall s between two orders passed on to the graph (the latest waiting one is kept)
max_lines_per_second: 100    # valid lines a wall second from one peer (OpenCPN's autopilot output: 4 a second)
rejected_clear_s: 10.0       # sim s without a rejection of a cause before its alarm clears
track_input_timeout_s: 10.0  # wall s without APB/RMB/XTE, once a leg is steered, before track_input_lost
max_clients: 8               # TCP clients at once
