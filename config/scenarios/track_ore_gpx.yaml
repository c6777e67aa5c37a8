# track_ore_calm with its route from a GPX file, as a chart plotter exports it (config/routes/ore_zigzag.gpx, an
# OpenCPN route export placed at the default datum): paper 1's ore carrier (7 m/s), six 6000 m legs on 000, 045,
# 330, 060, 330, 030 deg in calm water, a 1 kn current setting east; the autopilot's ILOS track mode (ore_track).
vessel: ore_carrier
duration_s: 5400.0
seed: 1
initial_heading_deg: 0.0
current:
  speed_kn: 1.0
  direction_deg: 90.0
route_gpx: ore_zigzag
autopilot: ore_track
gains: default
