# Operability polars of the cruise ship in sea state 5 (Hs 3.25 m; T0 9.7 s, the most probable
# modal period, and 16 s, the long-period end that reaches the 21.5 s roll resonance): 4 speeds x
# 7 relative wave headings (0 following .. 180 head seas) x 3 seeds x 3 designs = 504 cases.
# The autopilot holds 000 in every case; "none" is the reference of each roll reduction.
name: polar_ss5
scenario: cruise_ss5
engine: fast
duration_s: 300.0
window_start_s: 100.0
speeds_kn: [7.0, 12.0, 17.0, 23.0]
seas:
  - {significant_height_m: 3.25, modal_period_s: 9.7}
  - {significant_height_m: 3.25, modal_period_s: 16.0}
headings_deg: [0, 30, 60, 90, 120, 150, 180]
seeds: [1, 2, 3]
designs:
  - {name: none}
  - {name: fwlqr, stabilizer: bridge}
  - {name: lqr, stabilizer: bridge, method: lqr}
gains: [cruise_pod]
