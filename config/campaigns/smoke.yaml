# A tiny grid (8 cases, seconds): the campaign machinery end to end.
name: smoke
scenario: cruise_ss5
engine: fast
duration_s: 60.0
window_start_s: 20.0
speeds_kn: [23.0]
seas: [{significant_height_m: 3.25, modal_period_s: 16.0}]
headings_deg: [60, 90]
seeds: [1, 2]
designs:
  - {name: none}
  - {name: fwlqr, stabilizer: bridge}
gains: [cruise_pod]
