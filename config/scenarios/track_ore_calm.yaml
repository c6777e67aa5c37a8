# Track control, paper 1's ore carrier (7 m/s): a zig-zag route of six 6000 m legs in calm water
# with a 1 kn current setting east, across the track. The autopilot steers heading through its ILOS
# track mode (config/autopilot/ore_track). python scripts/reproduce.py track runs it with plain LOS beside.
# legs on 000, 045, 330, 060, 330, 030: turns +45, -75, +90, -90, +60 deg
vessel: ore_carrier
duration_s: 5400.0
seed: 1
initial_heading_deg: 0.0
current:
  speed_kn: 1.0
  direction_deg: 90.0
route:
  - {north_m: 0.0, east_m: 0.0}
  - {north_m: 6000.0, east_m: 0.0}
  - {north_m: 10242.6, east_m: 4242.6}
  - {north_m: 15438.8, east_m: 1242.6}
  - {north_m: 18438.8, east_m: 6438.8}
  - {north_m: 23634.9, east_m: 3438.8}
  - {north_m: 28831.1, east_m: 6438.8}
autopilot: ore_track
gains: default
