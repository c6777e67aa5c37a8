# The stabilizer of the full bridge graph: paper 2's FW-LQR on fins and pods, switched on from the
# start (the autopilot steers with the pods; the stabilizer adds a +/-5 deg share, see
# roll_stabilizer/sharing.py). Weight at the wave-spectrum peak of the long-period sea state 5
# used by the bridge scenarios (T0 = 16 s: w0 = 0.39 rad/s).
method: fwlqr
actuators: [fin, pod]
design_frequency_rad_s: null
nominal_search: {omega_min_rad_s: 0.1, omega_max_rad_s: 1.98, omega_step_rad_s: 0.04}
lqr:                # used after a run-time switch to method lqr (ros2 param set /stabilizer method lqr)
  q: {v: 0.0, p: 100.0, r: 0.0, phi: 1000.0, psi: 10.0, alpha: 0.0, delta_rate: 0.0, delta: 0.0}
  r: {fin: 1.0, pod: 1.0}
fwlqr:
  rho: 0.1
  roll_weight:
    peak_frequency_rad_s: 0.39
    peak_gain: 20.0
    floor_gain: 10.0    # heavy weight on slow roll too: the heel of a turn
    damping: 0.3
switch_on_time_s: 0.0
fin_limit_deg: 20.0
pod_limit_deg: 5.0
