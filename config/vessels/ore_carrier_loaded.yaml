# The ore carrier of paper 1 loaded: the ship the autotune is for (docs/autotune.md). Same hull, length, speed,
# steering gear and resistance coefficients as config/vessels/ore_carrier.yaml; Nomoto's K and every time
# constant (so T = T1 + T2 - T3) 30 % larger.
#
# Why larger, and both: a ship's manoeuvring model is usually taken at her sea trial, and ore carriers run their
# trials in ballast, trimmed by the stern, where they are most course-stable. Loaded to her marks (deeper, even
# keel, a full form) she is less course-stable. In Nomoto's model from the linear sway-yaw derivatives, K' and the
# time constants T' share one denominator, the stability index C = Y_v N_r - N_v (Y_r - m') (Clarke et al. 1983;
# Fossen 2011, sec. 7.2), so a smaller C makes both larger together; the added mass and yaw inertia of the deeper
# hull grow T further. The shipped `default` gains, tuned on the design model, still steer her, but were not tuned
# for her.
model: nomoto_ore_carrier
bridge:
  controllers: [autopilot]
  gains: default
  autopilot: default
length_m: 300.0
speed_m_s: 7.0
nomoto:            # non-dimensional by L/U: Table 2's x 1.3
  T1: 8.918
  T2: 0.455
  T3: 1.014
  K: 3.224
steering_gear:
  time_constant_s: 2.5
  rate_limit_deg_s: 3.0
  backlash_deg: 1.0
  angle_limit_deg: 35.0
energy_loss:
  a_vv: 0.0282
  a_rr: 0.8290
  a_dd: 0.1316
sample_period_s: 0.1
substeps: 2
