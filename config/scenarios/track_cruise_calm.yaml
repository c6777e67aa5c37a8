# Track control, paper 2's cruise ship at 23 kn: a zig-zag route of six 12000 m legs in calm water with
# a 1 kn current setting east, across the track; autopilot (ILOS track mode) and roll stabilizer.
# legs on 000, 045, 330, 060, 330, 030: turns +45, -75, +90, -90, +60 deg
vessel: cruise_ship
speed_kn: 23.0
duration_s: 6400.0
seed: 1
initial_heading_deg: 0.0
current:
  speed_kn: 1.0
  direction_deg: 90.0
route:
  - {north_m: 0.0, east_m: 0.0}
  - {north_m: 12000.0, east_m: 0.0}
  - {north_m: 20485.3, east_m: 8485.3}
  - {north_m: 30877.6, east_m: 2485.3}
  - {north_m: 36877.6, east_m: 12877.6}
  - {north_m: 47269.9, east_m: 6877.6}
  - {north_m: 57662.2, east_m: 12877.6}
autopilot: cruise
gains: cruise_pod
