"""Design core of the roll stabilizer (paper 2): LQR, nominal plant (eq. 27), FW-LQR (eqs. 28-43).

Everything runs on generic matrices and on a small synthetic plant with the structure of eqs.
17-19 (mass-spring roll, yaw integrator, fin lag, second-order pod), written here.
"""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
import scipy.linalg

from roll_stabilizer import statespace as ss
from roll_stabilizer.config import DesignMethod, StabilizerConfig, load_stabilizer_config
from roll_stabilizer.controller import step
from roll_stabilizer.errors import RiccatiError, StabilizabilityError, WeightMatrixError
from roll_stabilizer.fwlqr import LtiWeight, SecondOrderWeight, augment, fwlqr, input_weight, output_weight
from roll_stabilizer.lqr import lqr
from roll_stabilizer.nominal import frequency_grid, frequency_response, nominal_plant
from roll_stabilizer.statespace import Actuator
from roll_stabilizer.stabilizer import design_stabilizer
from ship_base.config import ConfigError, load
from ship_sim.cruise.model import linear_model
from ship_sim.integrate import rk4_substeps
from ship_sim.vessel import load_model

# --------------------------------------------------------------------------------------------
# A synthetic plant of the structure of eqs. 17-19
# --------------------------------------------------------------------------------------------


def synthetic_plant(omega: float, speed: float = 11.8) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, E, C)`` of a toy ship at wave frequency ``omega`` [rad/s] and speed [m/s].

    Roll: ``p' = -2 z w_n p - w_n^2 phi + k_f U^2 alpha + k_p delta + K_W / I`` with an added
    inertia that grows with frequency (so the plant family depends on omega); sway and yaw are
    first-order lags with an integrator for psi; fin lag T = 0.5 s; pod 2nd order (3 rad/s, 0.85).
    """
    inertia = 1.0 + 0.4 * omega / (1.0 + omega)  # (I + a44(w)) / I, dimensionless
    w_n2 = 0.09 / inertia  # roll natural frequency^2 [1/s^2]
    b44 = (0.01 + 0.01 * omega) / inertia
    k_f = 2.0e-4 * speed**2 / inertia  # fin roll moment per rad, per unit inertia
    k_p = 0.05 / inertia
    A = np.zeros((8, 8))
    A[ss.V, ss.V] = -0.05
    A[ss.V, ss.R] = -0.3
    A[ss.P, ss.P] = -b44
    A[ss.P, ss.PHI] = -w_n2
    A[ss.P, ss.ALPHA] = k_f
    A[ss.P, ss.DELTA] = k_p
    A[ss.P, ss.V] = 0.002
    A[ss.R, ss.R] = -0.08
    A[ss.R, ss.ALPHA] = 1.0e-6 * speed**2
    A[ss.R, ss.DELTA] = -0.01
    A[ss.V, ss.ALPHA] = -1.0e-4 * speed**2
    A[ss.V, ss.DELTA] = 0.2
    A[ss.PHI, ss.P] = 1.0
    A[ss.PSI, ss.R] = 1.0
    A[ss.ALPHA, ss.ALPHA] = -1.0 / 0.5
    A[ss.DELTA, ss.DELTA_RATE] = 1.0
    A[ss.DELTA_RATE, ss.DELTA] = -9.0
    A[ss.DELTA_RATE, ss.DELTA_RATE] = -2.0 * 0.85 * 3.0
    B = np.zeros((8, 2))
    B[ss.ALPHA, 0] = 1.0 / 0.5
    B[ss.DELTA_RATE, 1] = 9.0
    E = np.zeros((8, 3))
    E[ss.V, 0] = 1.0 / 5.0e7
    E[ss.P, 1] = 1.0 / (2.0e10 * inertia)
    E[ss.R, 2] = 1.0 / 2.0e11
    C = np.zeros((2, 8))
    C[0, ss.PHI] = 1.0
    C[1, ss.PSI] = 1.0
    return A, B, E, C


def fw_config(**changes) -> StabilizerConfig:
    data = {"method": "fwlqr", "actuators": ["fin", "pod"], "fwlqr": {"rho": 0.1, "roll_weight": {"peak_frequency_rad_s": 0.3, "peak_gain": 10.0}}}
    data.update(changes)
    return load(StabilizerConfig, data)


LQR_WEIGHTS = {"q": {"p": 100.0, "phi": 1000.0, "psi": 10.0}, "r": {"fin": 1.0, "pod": 1.0}}

# --------------------------------------------------------------------------------------------
# LQR (eqs. 20-23)
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("a, b, q, r", [(-0.5, 2.0, 3.0, 0.1), (0.7, 1.0, 1.0, 1.0), (0.0, 0.3, 10.0, 2.0)])
def test_scalar_lqr_matches_closed_form(a, b, q, r):
    # x' = a x + b u, J = q x^2 + r u^2: P = r (a + sqrt(a^2 + b^2 q / r)) / b^2, pole -sqrt(a^2 + b^2 q / r)
    root = np.sqrt(a * a + b * b * q / r)
    res = lqr([[a]], [[b]], [[q]], [[r]])
    assert res.P[0, 0] == pytest.approx(r * (a + root) / b**2, rel=1e-9)
    assert res.K[0, 0] == pytest.approx((a + root) / b, rel=1e-9)
    assert res.closed_loop_poles[0].real == pytest.approx(-root, rel=1e-9)


def test_lqr_matches_python_control_on_ship_structure():
    A, B, _, _ = synthetic_plant(0.3)
    Q = np.diag([0, 100, 0, 1000, 10, 0, 0, 0.0])
    R = np.diag([1.0, 2.0])
    ours = lqr(A, B, Q, R)
    K, P, _ = control.lqr(A, B, Q, R)
    np.testing.assert_allclose(ours.K, K, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(ours.P, P, rtol=1e-6, atol=1e-9)
    assert np.all(ours.closed_loop_poles.real < 0)


def test_cross_term_are_matches_the_reduction_of_eq_41():
    rng = np.random.default_rng(5)
    n, m = 6, 2
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    H = rng.normal(size=(n + m, n + m))
    joint = H @ H.T + 0.1 * np.eye(n + m)  # [[Q, N], [N^T, R]] positive definite
    Q, N, R = joint[:n, :n], joint[:n, n:], joint[n:, n:]
    ours = lqr(A, B, Q, R, N)
    # eq. 41 folds the cross term into A and Q: another route than the solver's s= argument
    RiN = np.linalg.solve(R, N.T)
    P = scipy.linalg.solve_continuous_are(A - B @ RiN, B, Q - N @ RiN, R)
    np.testing.assert_allclose(ours.P, P, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(ours.K, np.linalg.solve(R, B.T @ P + N.T), rtol=1e-7, atol=1e-9)
    assert not np.allclose(ours.K, lqr(A, B, Q, R).K)  # the cross term matters here


# --------------------------------------------------------------------------------------------
# Bad input: a clear error naming the cause
# --------------------------------------------------------------------------------------------


def test_fins_at_zero_speed_are_unstabilisable():
    A, B, _, _ = synthetic_plant(0.3, speed=0.0)
    Q = np.diag([0, 100, 0, 1000, 10, 0, 0, 0.0])
    with pytest.raises(StabilizabilityError, match=r"unstabilisable.*psi.*fin"):
        lqr(A, B[:, [0]], Q, np.eye(1), state_names=ss.STATE_NAMES, input_names=["fin"])
    cfg = load(StabilizerConfig, {"method": "lqr", "actuators": ["fin"], "design_frequency_rad_s": 0.3, "lqr": LQR_WEIGHTS})
    with pytest.raises(ValueError, match="unstabilisable"):
        design_stabilizer(cfg, lambda w: synthetic_plant(w, speed=0.0), 0.1)


def test_zero_input_column_is_named():
    A = np.array([[0.1, 0.0], [0.0, -1.0]])
    B = np.array([[0.0, 0.0], [0.0, 1.0]])
    with pytest.raises(StabilizabilityError, match=r"lambda=0\.1.*B column of fin is zero"):
        lqr(A, B, np.eye(2), np.eye(2), state_names=["a", "b"], input_names=["fin", "pod"])


@pytest.mark.parametrize(
    "Q, R, match",
    [
        (np.diag([1.0, -0.5]), np.eye(1), "Q is indefinite"),
        (np.array([[1.0, 2.0], [0.0, 1.0]]), np.eye(1), "Q is not symmetric"),
        (np.eye(2), np.array([[0.0]]), "R is not positive definite"),
        (np.eye(2), np.array([[-1.0]]), "R is not positive definite"),
    ],
)
def test_bad_weights_raise(Q, R, match):
    A = np.array([[0.0, 1.0], [-1.0, -0.1]])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(WeightMatrixError, match=match):
        lqr(A, B, Q, R)


def test_indefinite_cross_weight_raises():
    A = np.array([[0.0, 1.0], [-1.0, -0.1]])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(WeightMatrixError, match="cross weight"):
        lqr(A, B, np.eye(2), np.eye(1), N=np.array([[2.0], [0.0]]))


def test_unweighted_integrator_is_an_are_failure():
    A, B, _, _ = synthetic_plant(0.3)
    Q = np.diag([0, 100, 0, 1000, 0.0, 0, 0, 0])  # psi (an integrator) not weighted
    with pytest.raises(RiccatiError, match=r"no stabilising solution.*psi.*imaginary axis"):
        lqr(A, B, Q, np.eye(2), state_names=ss.STATE_NAMES)


def test_solver_failure_is_wrapped(monkeypatch):
    def broken(*args, **kwargs):
        raise np.linalg.LinAlgError("Failed to find a finite solution.")

    monkeypatch.setattr(scipy.linalg, "solve_continuous_are", broken)
    with pytest.raises(RiccatiError, match="ARE solver failed: Failed to find"):
        lqr([[1.0]], [[1.0]], [[1.0]], [[1.0]])


def test_non_stabilising_solution_is_refused(monkeypatch):
    # A solver that returns the anti-stabilising root of the scalar ARE must be caught.
    monkeypatch.setattr(scipy.linalg, "solve_continuous_are", lambda A, B, Q, R, s: np.array([[1.0 - np.sqrt(2.0)]]))
    with pytest.raises(RiccatiError, match="not stabilising"):
        lqr([[1.0]], [[1.0]], [[1.0]], [[1.0]])


def test_unstable_weight_and_bad_rho_raise():
    with pytest.raises(WeightMatrixError, match="must be stable"):
        SecondOrderWeight(1.0, 1.0, 1.0, -0.1, 1.0)
    with pytest.raises(WeightMatrixError, match="rho must be positive"):
        input_weight(0.0, 2)


# --------------------------------------------------------------------------------------------
# Weights and the augmented plant (eqs. 30-39)
# --------------------------------------------------------------------------------------------


def test_w11_realisation_matches_its_transfer_function():
    rng = np.random.default_rng(11)
    w = SecondOrderWeight(*rng.uniform(0.2, 3.0, 5))
    A1, b1, c1, d1 = w.state_space()
    omega = np.linspace(0.05, 5.0, 50)
    ss = frequency_response(A1, b1[:, None], c1[None, :], omega, np.array([[d1]]))[:, 0, 0]
    s = 1j * omega
    np.testing.assert_allclose(ss, (w.d1 * s**2 + w.d2 * s + w.d3) / (s**2 + w.n2 * s + w.n3), rtol=1e-10)


def test_peak_weight_peaks_where_asked():
    w = SecondOrderWeight.peak(0.65, peak_gain=10.0, floor_gain=2.0, damping=0.25)
    omega = np.linspace(0.01, 10.0, 20001)
    mag = w.magnitude(omega)
    assert omega[np.argmax(mag)] == pytest.approx(0.65, abs=1e-3)
    assert w.magnitude(np.array([0.65]))[0] == pytest.approx(10.0, rel=1e-12)
    assert w.magnitude(np.array([0.0]))[0] == pytest.approx(2.0, rel=1e-12)
    assert w.magnitude(np.array([1e4]))[0] == pytest.approx(2.0, rel=1e-5)


@pytest.mark.parametrize("dynamic_w2", [False, True])
def test_augmented_system_equals_weighted_plant(dynamic_w2):
    A, B, _, C = synthetic_plant(0.3)
    W1 = output_weight(SecondOrderWeight.peak(0.5, 8.0), 2)
    if dynamic_w2:  # w2(s) = rho (s + 1) / (s + 4) on each input: z2 = w2 u
        rho = 0.1
        W2 = LtiWeight(-4.0 * np.eye(2), np.eye(2), rho * (1.0 - 4.0) * np.eye(2), rho * np.eye(2))
    else:
        W2 = input_weight(0.1, 2)
    aug = augment(A, B, C, W1, W2)
    omega = frequency_grid()
    Z = frequency_response(aug.A, aug.B, aug.C, omega, aug.D)
    G = frequency_response(A, B, C, omega)
    np.testing.assert_allclose(Z[:, : aug.n_z1], W1.response(omega) @ G, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(Z[:, aug.n_z1 :], W2.response(omega), rtol=1e-9, atol=1e-12)
    # and the weight really is frequency dependent on roll only
    assert np.ptp(np.abs(W1.response(omega)[:, 0, 0])) > 5.0
    np.testing.assert_allclose(W1.response(omega)[:, 1, 1], 1.0)


def test_dynamic_input_weight_gives_the_cross_term():
    A, B, _, C = synthetic_plant(0.3)
    W1 = output_weight(SecondOrderWeight.peak(0.3, 10.0), 2)
    W2 = LtiWeight(-4.0 * np.eye(2), np.eye(2), -0.3 * np.eye(2), 0.1 * np.eye(2))
    res, aug = fwlqr(A, B, C, W1, W2)
    Rxx, Rxu, Ruu = aug.C.T @ aug.C, aug.C.T @ aug.D, aug.D.T @ aug.D
    assert np.any(Rxu)
    P = scipy.linalg.solve_continuous_are(aug.A, aug.B, Rxx, Ruu, s=Rxu)
    np.testing.assert_allclose(res.P, P, rtol=1e-6, atol=1e-9 * np.max(np.abs(P)))
    assert np.all(res.closed_loop_poles.real < 0)


# --------------------------------------------------------------------------------------------
# Nominal plant (eq. 27)
# --------------------------------------------------------------------------------------------


def test_frequency_grid_is_the_papers():
    g = frequency_grid()
    assert g.size == 48 and g[0] == pytest.approx(0.1) and g[-1] == pytest.approx(1.98)
    np.testing.assert_allclose(np.diff(g), 0.04)


def test_nominal_plant_known_answer():
    # G_w(s) = w^2 * 1000/(s + 1000): |G_c(jw) - G_w(jw)| ~ |c^2 - w^2|, so the minimax candidate
    # is the grid point nearest the mid-range of w^2: sqrt((0.01 + 1.98^2) / 2) = 1.402 -> 1.38 or
    # 1.42; 1.42 has max error 2.0164 - 0.01 = 2.0064 < 1.38's 3.9204 - 1.9044 = 2.016.
    def family(w):
        return np.array([[-1000.0]]), np.array([[1000.0 * w * w]]), np.zeros((1, 3)), np.array([[1.0]])

    nom = nominal_plant(family)
    assert nom.omega == pytest.approx(1.42)
    assert nom.worst_sigma.min() == pytest.approx(1.42**2 - 0.01, rel=1e-4)


def test_nominal_plant_matches_brute_force_with_python_control():
    grid = frequency_grid(0.1, 1.98, 0.16)
    nom = nominal_plant(synthetic_plant, grid)
    systems = [control.ss(*(lambda A, B, E, C: (A, B, C, np.zeros((2, 2))))(*synthetic_plant(w))) for w in grid]
    truth = [systems[i](1j * w) for i, w in enumerate(grid)]
    worst = [max(np.linalg.svd(sys(1j * w) - truth[i], compute_uv=False)[0] for i, w in enumerate(grid)) for sys in systems]
    np.testing.assert_allclose(nom.worst_sigma, worst, rtol=1e-9)
    assert nom.omega == pytest.approx(grid[int(np.argmin(worst))])
    np.testing.assert_array_equal(nom.A, synthetic_plant(nom.omega)[0])


# --------------------------------------------------------------------------------------------
# Whole designs and the run-time controller
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("actuators", [["fin"], ["pod"], ["fin", "pod"]])
@pytest.mark.parametrize("method", ["lqr", "fwlqr"])
def test_designs_use_only_their_actuators(method, actuators):
    """(Stability is the design's own check: a gain that does not stabilise is refused, tested above.)"""
    cfg = fw_config(method=method, actuators=actuators, lqr=LQR_WEIGHTS)
    d = design_stabilizer(cfg, synthetic_plant, 0.1)
    assert d.method is DesignMethod(method)
    unused = [a.column for a in (Actuator.FIN, Actuator.POD) if a.value not in actuators]
    assert not np.any(d.controller.K_x[unused]) and not np.any(d.controller.K_xi[unused])
    assert d.controller.n_states == (2 if method == "fwlqr" else 0)
    assert d.nominal is not None and d.design_frequency == d.nominal.omega
    print(f"design {method} {actuators}: nominal {d.design_frequency:.2f} rad/s, {1e3 * d.design_time:.1f} ms")


def test_controller_loop_matrix_is_the_designed_closed_loop():
    # Plant + controller filter with u = -K_x x - K_xi xi must have the eigenvalues of Abar - Bbar K.
    d = design_stabilizer(fw_config(design_frequency_rad_s=0.3), synthetic_plant, 0.1)
    A, B, _, _ = synthetic_plant(0.3)
    c = d.controller
    top = np.hstack([A - B @ c.K_x, -B @ c.K_xi])
    bottom = np.hstack([c.B_xi_x - c.B_xi_u @ c.K_x, c.A_xi - c.B_xi_u @ c.K_xi])
    loop = np.linalg.eigvals(np.vstack([top, bottom]))
    np.testing.assert_allclose(np.sort_complex(loop), np.sort_complex(d.gain.closed_loop_poles), rtol=1e-8, atol=1e-10)


def _simulate_roll(design, omega_wave: float, t_end: float, dt: float = 0.1) -> tuple[float, float]:
    """Roll amplitude before and after switch-on (half-way) under a sinusoidal roll moment."""
    A, B, E, C = synthetic_plant(omega_wave)
    moment = 2.0e6  # N m: about 0.03 rad of roll at resonance open loop, no saturation

    def f(t, x, u, _):
        return A @ x + B @ u + E[:, 1] * moment * np.sin(omega_wave * t)

    n = int(round(t_end / dt))
    x = np.zeros(8)
    xi = design.controller.initial_state()
    roll = np.empty(n)
    for k in range(n):
        t = k * dt
        u, xi = step(design.controller, xi, x, dt, active=t >= t_end / 2)
        x = rk4_substeps(f, t, x, u, None, dt, 1)
        roll[k] = x[ss.PHI]
    quarter = n // 4
    return float(np.ptp(roll[quarter : 2 * quarter])), float(np.ptp(roll[3 * quarter :]))


def test_switched_on_controller_cuts_roll_in_time_domain():
    d = design_stabilizer(fw_config(design_frequency_rad_s=0.3), synthetic_plant, 0.1)
    before, after = _simulate_roll(d, 0.3, 800.0)
    assert before > 0.01
    assert after < 0.3 * before


def test_step_before_switch_on_saturation_and_other_dt():
    d = design_stabilizer(fw_config(design_frequency_rad_s=0.3), synthetic_plant, 0.1)
    c = d.controller
    x = np.zeros(8)
    x[ss.PHI] = 0.3  # a huge roll: commands saturate
    u, xi = step(c, c.initial_state(), x, 0.1, active=False)
    np.testing.assert_array_equal(u, 0.0)
    assert np.any(xi != 0.0)  # filters run before switch-on
    u, _ = step(c, c.initial_state(), x, 0.1)
    np.testing.assert_allclose(np.abs(u), [20.0 * np.pi / 180.0, 5.0 * np.pi / 180.0])
    # exact discretisation: two steps of 0.05 s equal one of 0.1 s with x and u held
    small = np.zeros(8)
    small[ss.PHI] = 1e-4
    u1, full = step(c, c.initial_state(), small, 0.1, active=False)
    _, half = step(c, c.initial_state(), small, 0.05, active=False)
    _, half = step(c, half, small, 0.05, active=False)
    np.testing.assert_allclose(half, full, rtol=1e-10, atol=1e-16)


# --------------------------------------------------------------------------------------------
# Configuration
# --------------------------------------------------------------------------------------------


def test_default_config_loads_and_designs():
    cfg = load_stabilizer_config("default")
    assert cfg.method is DesignMethod.FWLQR and cfg.actuators == (Actuator.FIN, Actuator.POD)
    assert cfg.switch_on_time == 200.0 and cfg.fwlqr.rho == 0.1
    np.testing.assert_allclose(np.degrees(cfg.limits), [20.0, 5.0])
    d = design_stabilizer(cfg, synthetic_plant, 0.1)
    assert d.w11 is not None and d.w11.magnitude(np.array([0.39]))[0] == pytest.approx(10.0)


@pytest.mark.parametrize(
    "change, match",
    [
        ({"actuators": ["fin", "rudder"]}, r"actuators\[1\]: expected one of 'fin', 'pod'"),
        ({"method": "hinf"}, "method: expected one of 'lqr', 'fwlqr'"),
        ({"actuators": []}, "at least one"),
        ({"actuators": ["pod", "pod"]}, "at most once"),
        ({"method": "lqr"}, "method lqr needs"),
        ({"fin_limit_deg": 120.0}, r"fin_limit_deg: expected a fin angle limit in deg.*<= 90.*found 120"),
        ({"colour": "red"}, "unknown key 'colour'"),
        ({"fwlqr": {"roll_weight": {"coefficients": [1.0, 2.0, 3.0]}}}, "five numbers"),
        ({"fwlqr": {"roll_weight": {"coefficients": [1.0, 2.0, 3.0, 0.0, 1.0]}}}, "must be stable"),
    ],
)
def test_bad_config_raises(change, match):
    data = {"method": "fwlqr", "actuators": ["fin", "pod"]}
    data.update(change)
    with pytest.raises(ConfigError, match=match):
        load(StabilizerConfig, data)


def test_replace_keeps_enums():
    cfg = dataclasses.replace(fw_config(), actuators=("pod",))
    assert cfg.actuators == (Actuator.POD,)


def test_heading_weight_scales_the_psi_output_weight():
    W1 = output_weight(SecondOrderWeight.peak(0.3, 5.0), 2, heading_weight=0.25)
    np.testing.assert_allclose(W1.response(np.array([0.1, 1.0]))[:, 1, 1], 0.25)
    with pytest.raises(WeightMatrixError, match="heading weight must be positive"):
        output_weight(None, 2, heading_weight=0.0)


def test_reproduce_metrics_against_closed_forms():
    from ship_bridge.reproduce.roll_loop import Trace, amplitude, reduction, rms

    t = np.arange(0.0, 400.0, 0.1)
    roll = np.where(t < 200.0, 0.1, 0.025) * np.sin(0.3 * t)
    tr = Trace(t=t, wave=0 * t, roll=roll, yaw=0 * t, fin=0 * t, pod=0 * t, pod_rate=0 * t)
    assert amplitude(tr, (300.0, 400.0)) == pytest.approx(0.025, rel=1e-3)
    assert rms(tr, (0.0, 200.0)) == pytest.approx(0.1 / np.sqrt(2.0), rel=1e-2)
    assert reduction(amplitude(tr, (300.0, 400.0)), amplitude(tr, (0.0, 200.0))) == pytest.approx(75.0, abs=0.1)


# --------------------------------------------------------------------------------------------
# With the cruise-ship plant's own constant-coefficient model (issue 4)
# --------------------------------------------------------------------------------------------


def _cruise_family(speed_kn: float):
    m = load_model(speed_kn)

    def family(omega):
        lm = linear_model(m, omega)
        return lm.A, lm.B, lm.E, lm.C

    return family


def test_cruise_ship_fins_at_zero_speed_are_refused():
    cfg = dataclasses.replace(load_stabilizer_config("default"), actuators=("fin",))
    with pytest.raises(StabilizabilityError, match=r"psi.*not reachable from fin"):
        design_stabilizer(cfg, _cruise_family(0.0), 0.1)
