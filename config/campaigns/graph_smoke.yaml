# The node graph as a campaign engine: 4 cases of 60 s (about 10 s each through bringup), each graph
# on its worker's own ROS domain. The same cases with --engine fast give the same table to 1e-9.
name: graph_smoke
scenario: cruise_ss5
engine: graph
duration_s: 60.0
window_start_s: 20.0
speeds_kn: [23.0]
seas: [{significant_height_m: 3.25, modal_period_s: 16.0}]
headings_deg: [60, 90]
seeds: [1]
designs:
  - {name: none}
  - {name: fwlqr, stabilizer: bridge}
gains: [cruise_pod]
