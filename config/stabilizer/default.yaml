# Roll stabilizer of paper 2 (Lee et al.): FW-LQR on fins and pods, nominal plant by eq. 27.
# Angles in deg only in keys ending _deg; frequencies in rad/s; weights per SI unit squared.
method: fwlqr                 # lqr | fwlqr
actuators: [fin, pod]         # any of: fin, pod (columns of u = [alpha_c, delta_c])
design_frequency_rad_s: null  # null: nominal plant by eq. 27 over the grid below
nominal_search:               # the paper's grid, 0.1..1.98 rad/s step 0.04
  omega_min_rad_s: 0.1
  omega_max_rad_s: 1.98
  omega_step_rad_s: 0.04
lqr:                          # used when method: lqr (paper's regular-wave runs); Q, R diagonals
  q: {v: 0.0, p: 100.0, r: 0.0, phi: 1000.0, psi: 10.0, alpha: 0.0, delta_rate: 0.0, delta: 0.0}
  r: {fin: 1.0, pod: 1.0}
fwlqr:                        # W1 = diag(w11, 1), W2 = rho (eqs. 30-32)
  rho: 0.1
  roll_weight:                # w11 peaks at peak_frequency_rad_s (null: the design frequency)
    peak_frequency_rad_s: 0.39  # wave-spectrum peak of sea state 5 with T0 16 s (the sea whose roll spectrum peaks at 0.3 rad/s, as the paper's): its best case
    peak_gain: 10.0
    floor_gain: 1.0
    damping: 0.3
switch_on_time_s: 200.0       # paper: 400 s runs, controller on at 200 s
fin_limit_deg: 20.0           # paper: fin saturation 20 deg
pod_limit_deg: 5.0            # paper: pod saturation 5 deg
