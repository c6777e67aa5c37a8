# The ore carrier of paper 1 (Ahn et al. 2009), Table 2. Table 1 (particulars) is empty in the paper,
# so L and U are our choice: L = 300 m (a Capesize ore carrier) at U = 7 m/s (13.6 kn) gives
# L/U = 42.9 s, the time scale at which the paper's rise (~90 s) and settling (~210 s) times for a
# 30 deg course change come out (see README, "Choices where the paper is silent").
model: nomoto_ore_carrier
bridge:            # what sails with this ship unless a scenario says otherwise (live runs, scenarios)
  controllers: [autopilot]
  gains: default             # RCGA energy-optimal PD for 5-90 deg course changes (config/gains)
  autopilot: default         # setpoint stepped as in paper 1
  sensors: ore_carrier       # live runs: the autopilot reads these instruments (config/sensors), not the true state
length_m: 300.0
speed_m_s: 7.0
nomoto:            # non-dimensional by L/U (Table 2)
  T1: 6.86
  T2: 0.35
  T3: 0.78
  K: 2.48
steering_gear:     # Nomoto, Yoshimura & Kose (1973), as listed in Table 2
  time_constant_s: 2.5
  rate_limit_deg_s: 3.0
  backlash_deg: 1.0          # total width 2*delta_b
  angle_limit_deg: 35.0      # not in the paper: the usual SOLAS hard-over angle
energy_loss:       # eq. 5 coefficients (Table 2)
  a_vv: 0.0282
  a_rr: 0.8290
  a_dd: 0.1316
sample_period_s: 0.1   # control period: state out, command in
substeps: 2            # RK4 steps per period (h = 0.05 s << T_E = 2.5 s)
