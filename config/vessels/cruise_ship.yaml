# The cruise ship of paper 2 (Lee, Lee, Rhee & Choi), sway-roll-yaw with fins and pods.
# Choices where the paper is silent are explained in docs/cruise_ship.md.
model: bem_cruise_ship
bridge:                           # what sails with this ship unless a scenario says otherwise
  controllers: [autopilot, stabilizer]
  gains: cruise_pod               # the pods' PD (config/gains)
  autopilot: cruise               # limited rate of turn (config/autopilot)
  stabilizer: bridge              # FW-LQR on fins and pods, sharing the pods with the autopilot
  live_sea: ss5                   # make live: paper 2's sea state 5, beam seas
  sensors: cruise_ship            # make live: the autopilot reads these instruments (config/sensors), not the true state
hull:
  length_m: 243.0                 # paper: Lpp ~ 243 m
  beam_m: 35.0                    # typical of 240-250 m cruise ships (B/L ~ 0.144)
  draft_m: 8.2
  section_exponent: 8.0           # superellipse sections: Cm = 0.978
  waterline_exponent_fore: 2.0    # fine bow ...
  waterline_exponent_aft: 4.0     # ... fuller stern: Cp = 0.733, Cb = 0.718, LCB 6.9 m aft, 51,290 t
  gm_m: 1.9                       # cruise ships: 1.8-2 m
  roll_gyradius_over_beam: 0.38
  yaw_gyradius_over_length: 0.25
  water_density_kg_m3: 1025.0
  frontal_area_m2: 1050.0          # beam x 30 m of superstructure (air resistance in the surge balance; our estimate)
roll_damping:                     # Kawahara, Maekawa & Ikeda (2009) + Ikeda speed corrections
  bilge_keel_length_m: 60.0       # ~ L/4 amidships (typical; paper silent)
  bilge_keel_height_m: 0.5        # b_BK/B = 0.014, inside the formula's 0.01-0.06
  design_amplitude_deg: 5.0       # equivalent linear damping taken at 5 deg roll amplitude
  quadratic: true                 # time domain: eddy and bilge keels as B2 |p| p (designs: linear at 5 deg)
fins:                             # Table 1 (NACA 0015, AR 1.5, 5 m^2, tilt 15 deg, taper 0.45, T 0.5 s)
  area_m2: 5.0
  aspect_ratio: 1.5
  sweep_deg: 0.0
  tilt_deg: 15.0
  taper_ratio: 0.45
  time_constant_s: 0.5
  angle_limit_deg: 20.0           # saturation used in the paper's simulations
  x_m: 20.0                       # centre of pressure, 20 m forward of midship (our choice)
  y_m: 17.0                       # at the bilge, inside the beam (B/2 = 17.5 m)
  z_m: 7.7                        # below the waterline, above the keel (T = 8.2 m)
pods:                             # Table 2 (McTaggart 2008)
  diameter_m: 5.6
  rps_at_design_speed: 3.33
  design_speed_kn: 23.0           # n scales with U (propeller law) at other speeds
  wake_fraction: 0.05             # pulling pods in nearly undisturbed flow
  kt_coefficients: [0.33, -0.2539, -0.15] # ~ B4-70 at P/D ~ 0.8 (zero thrust at J 0.86): thrust = resistance / (1 - t) at 23 kn
  natural_frequency_rad_s: 3.0
  damping_ratio: 0.85
  angle_limit_deg: 35.0           # maximum deflection (the stabiliser's 5 deg is a controller limit)
  x_m: -115.0                     # near the aft perpendicular (L/2 = 121.5 m)
  z_m: 6.0                        # shaft centre below the waterline (tip 8.8 m, just below the keel)
speed_kn: 23.0                    # the paper's 23 kn; also run at 7 kn
hydro_database: cruise_ship_v1.npz
memory_fit_tolerance: 0.01
sample_period_s: 0.1
substeps: 2
