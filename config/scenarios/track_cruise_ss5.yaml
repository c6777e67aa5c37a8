# As track_cruise_calm in sea state 5 (ITTC, Hs 3.25 m, T0 16 s: the bridge scenario's, whose roll reaches the
# ship's resonance; at 9.7 s it barely rolls) from port, beam on: the sea keeps its
# direction relative to the bow through the turns (the plant's waves are long-crested in body axes).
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
waves:
  kind: irregular
  significant_height_m: 3.25
  modal_period_s: 16.0
  direction_deg: 90.0
autopilot: cruise
gains: cruise_pod
