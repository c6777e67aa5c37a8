"""The fast plant steps equal the reference RK4 steps (to rounding) and their building blocks are exact.

Tolerances: one control period agrees to 1e-14 rad (ore carrier) and to 1e-12 of each state's
scale (cruise ship; the sum order of 77-state matrix products differs); a 400 s cruise-ship run
in sea state 5 with the pods saturating agrees to 1e-9 of each state's range.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ship_sim import ore_carrier as oc
from ship_sim.cruise import pods
from ship_sim.cruise.model import ALPHA, DELTA, DELTA_DOT, N_BASE, P, PHI, PSI, PlantInput, V, R, Y, derivatives
from ship_sim.cruise.period_map import FastStep, WaveStages, linear_split
from ship_sim.vessel import load_cruise_ship
from ship_sim.cruise.params import WavesConfig
from ship_sim.yaw_disturbance import YawDisturbance

DEG = math.pi / 180.0


# ---------------------------------------------------------------------------------------------
# ore carrier


def _random_ore_states(p: oc.OreCarrierParams, rng: np.random.Generator, n: int) -> np.ndarray:
    x = np.empty((n, 5))
    x[:, oc.XI] = rng.uniform(-0.3, 0.3, n)
    x[:, oc.XI_DOT] = rng.uniform(-0.01, 0.01, n)
    x[:, oc.PSI] = rng.uniform(-7.0, 7.0, n)  # unwrapped heading
    x[:, oc.DELTA] = rng.uniform(-p.steering.angle_limit, p.steering.angle_limit, n)
    x[:, oc.DELTA_REF] = x[:, oc.DELTA] + rng.uniform(-0.3, 0.3, n)  # far and near the servo's rate knee
    return x


def test_ore_carrier_fast_step_equals_reference_rk4(ore_carrier):
    p = ore_carrier.params
    rng = np.random.default_rng(11)
    x = _random_ore_states(p, rng, 300)
    cmd = rng.uniform(-1.0, 1.0, 300)  # beyond the 35 deg limit too
    r_d = rng.uniform(-1e-3, 1e-3, 300)
    ref = oc.step_reference(0.0, x, cmd, r_d, p)
    single = np.stack([oc.step(0.0, x[i], cmd[i], r_d[i], p) for i in range(300)])
    np.testing.assert_allclose(single, ref, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(oc.step(0.0, x, cmd, r_d, p), single)  # batch: the same operations on arrays
    assert np.array_equal(single[:, oc.DELTA_REF], ref[:, oc.DELTA_REF])  # backlash: exact
    # the servo's RK4 stages run as in the reference: the rudder agrees to the last bit in most cases
    assert np.mean(single[:, oc.DELTA] == ref[:, oc.DELTA]) > 0.9


def test_ore_carrier_closed_loop_trajectory_equals_reference(ore_carrier):
    """200 s of commands switching every 2 s (rate limit and backlash active) stay within 1e-11 rad."""
    p = ore_carrier.params
    rng = np.random.default_rng(5)
    xa = xb = oc.initial_state(p)
    worst = 0.0
    rudder = np.empty(2000)
    for k in range(2000):
        if k % 20 == 0:
            cmd = rng.uniform(-0.8, 0.8)
        xa = oc.step(k * 0.1, xa, cmd, 2e-4, p)
        xb = oc.step_reference(k * 0.1, xb, cmd, 2e-4, p)
        worst = max(worst, float(np.max(np.abs(xa - xb))))
        rudder[k] = xb[oc.DELTA]
    assert worst < 1e-11
    assert np.max(np.abs(np.diff(rudder))) > 0.99 * p.steering.rate_limit * p.sample_period  # the rate limit acted


def test_ore_carrier_hull_period_map_is_linear_rk4(ore_carrier):
    """G applied to (z, constant rudder, r_d) equals the reference RK4 with the servo at rest on that rudder."""
    p = dataclasses.replace(ore_carrier.params, steering=dataclasses.replace(ore_carrier.params.steering, backlash=0.0))
    G = oc.hull_period_map(p)
    assert G.shape == (3, 3 + 4 * p.substeps + 1)
    z, d, r_d = np.array([0.02, -0.001, 1.0]), 0.1, 3e-4
    x = np.array([z[0], z[1], z[2], d, d])
    ref = oc.step_reference(0.0, x, d, r_d, p)
    np.testing.assert_allclose(G @ np.concatenate([z, np.full(4 * p.substeps, d), [r_d]]), ref[:3], rtol=0, atol=1e-15)
    assert G[2, -1] == pytest.approx(p.sample_period, rel=1e-14)  # r_d enters the gyro only: dt * r_d


def test_ore_carrier_joint_state_is_the_derivative(ore_carrier):
    p = ore_carrier.params
    vessel = dataclasses.replace(ore_carrier, disturbance=YawDisturbance(std=0.01 * DEG).realise(3))
    x = _random_ore_states(p, np.random.default_rng(2), 1)[0]
    pos, vel = vessel.joint_state(12.3, x)
    xdot = oc.derivatives(12.3, x, (None, vessel.r_d(12.3)), p)
    np.testing.assert_array_equal(pos, [x[oc.PSI], x[oc.DELTA]])
    np.testing.assert_allclose(vel, [xdot[oc.PSI], xdot[oc.DELTA]], rtol=1e-15, atol=0)


# ---------------------------------------------------------------------------------------------
# cruise ship


@pytest.fixture(scope="module")
def sea_ship():
    return load_cruise_ship(seed=5, waves_config=WavesConfig(kind="irregular", significant_height=3.25, modal_period=9.7))


def _scales(x: np.ndarray) -> np.ndarray:
    """Per-state scale of a trajectory (n_steps, n): the range of each state, at least 1e-6 of its block's."""
    s = np.max(np.abs(x), axis=0)
    s[N_BASE:] = np.maximum(s[N_BASE:], 1e-6 * s[N_BASE:].max())
    return np.maximum(s, 1e-9)


def _random_cruise_state(ship, rng: np.random.Generator) -> np.ndarray:
    """A state from a short run (realistic memory states), perturbed."""
    x = ship.initial_state(0.2)
    for k in range(100):
        x = ship.step_reference(k * 0.1, x, np.array([0.2, -0.3]))
    return x * rng.uniform(0.5, 1.5, x.size)


def test_linear_split_reproduces_the_derivatives(sea_ship):
    m = sea_ship.model
    split = linear_split(m)
    rng = np.random.default_rng(7)
    x = _random_cruise_state(sea_ship, rng)
    wave = rng.normal(0.0, 1e7, 3)
    u = PlantInput(alpha_c=0.1, delta_c=-0.2, wave_force=lambda t: wave)
    ref = derivatives(0.0, x, u, m)
    tau_p = pods.forces(x[DELTA], m.speed, m.params.pods, m.hull.water_density, pods.inflow_angle(x[V], x[R], m.speed, m.params.pods))
    np.testing.assert_allclose(tau_p, tau_p[0] * split.pod_direction, rtol=1e-15)
    assert split.roll_quadratic == m.roll_quadratic > 0.0  # the vessel file's quadratic roll damping
    tau_q = np.array([0.0, -split.roll_quadratic * abs(x[P]) * x[P], 0.0])
    fast = split.a @ x + split.b @ np.array([0.1, -0.2]) + split.e @ (tau_p + tau_q + wave)
    np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_pod_side_force_on_floats_equals_the_array_model(sea_ship):
    m = sea_ship.model
    pp, rho = m.params.pods, m.hull.water_density
    f = pods.PodSideForce.build(m.speed, pp, rho)
    rng = np.random.default_rng(1)
    for d, v, r in zip(rng.uniform(-0.7, 0.7, 20), rng.uniform(-3, 3, 20), rng.uniform(-0.05, 0.05, 20)):
        ref = pods.forces(np.float64(d), m.speed, pp, rho, pods.inflow_angle(v, r, m.speed, pp))[0]
        assert f(d, v, r) == pytest.approx(ref, rel=1e-14)
    assert pods.PodSideForce.build(0.0, pp, rho)(0.3, 1.0, 0.01) == 0.0  # no pod force at zero speed, as forces()


def test_wave_stages_equal_the_wave_field(sea_ship):
    offsets = sea_ship._fast.period.offsets
    assert np.allclose(offsets, [0.0, 0.025, 0.05, 0.075, 0.1])
    stages = WaveStages.build(sea_ship.waves, offsets)
    scale = sum(np.abs(f.amplitude).sum() for f in sea_ship.waves.forces)
    for t in (0.0, 3.7, 123.4, 399.9):
        np.testing.assert_allclose(stages(t), sea_ship.waves.force(t + offsets), rtol=0, atol=1e-13 * scale)


def test_cruise_fast_step_equals_reference_rk4_in_one_period(sea_ship):
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = _random_cruise_state(sea_ship, rng)
        t = float(rng.uniform(0.0, 400.0))
        u = rng.uniform(-1.0, 1.0, 2)  # beyond both limits: clipped
        fast, ref = sea_ship.step(t, x, u), sea_ship.step_reference(t, x, u)
        np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-12 * np.maximum(np.abs(ref), _scales(ref[None, :])).max())
        np.testing.assert_allclose(fast[:N_BASE], ref[:N_BASE], rtol=1e-11, atol=1e-15)


def test_cruise_fast_trajectory_equals_reference_in_sea_state_5(sea_ship):
    """400 s in sea state 5, commands switching every 5 s and saturating the pods: within 1e-9 of each state's range."""
    rng = np.random.default_rng(9)
    n = 4000
    xa = xb = sea_ship.initial_state(0.0)
    fast = np.empty((n, xa.size))
    ref = np.empty((n, xa.size))
    for k in range(n):
        if k % 50 == 0:
            u = rng.uniform(-0.8, 0.8, 2)
        xa = sea_ship.step(k * 0.1, xa, u)
        xb = sea_ship.step_reference(k * 0.1, xb, u)
        fast[k], ref[k] = xa, xb
    scale = _scales(ref)
    assert np.max(np.abs(fast - ref) / scale) < 1e-9
    assert np.max(np.abs(ref[:, PHI])) > 1.0 * DEG and np.max(np.abs(ref[:, DELTA])) > 30.0 * DEG  # waves and pods acted


def test_cruise_fast_step_in_calm_water_and_batches():
    ship = load_cruise_ship()  # no waves
    assert ship._fast.waves is None
    x = ship.initial_state(0.0)
    for k in range(30):
        x = ship.step(k * 0.1, x, np.array([0.1, 0.3]))
    ref = ship.step_reference(3.0, x, np.array([0.1, 0.3]))
    np.testing.assert_allclose(ship.step(3.0, x, np.array([0.1, 0.3])), ref, rtol=1e-11, atol=1e-15 * np.abs(ref).max())
    batch = np.stack([x, 2.0 * x])  # batches take the reference path
    np.testing.assert_array_equal(ship.step(3.0, batch, np.array([0.1, 0.3])), ship.step_reference(3.0, batch, np.array([0.1, 0.3])))


def test_cruise_joint_state_as_before(sea_ship):
    x = _random_cruise_state(sea_ship, np.random.default_rng(4))
    x[ALPHA] = 25.0 * DEG  # beyond the 20 deg limit: the fin rate is nonzero
    pos, vel = sea_ship.joint_state(1.0, x)
    xdot = derivatives(1.0, x, PlantInput(alpha_c=x[ALPHA], delta_c=x[DELTA]), sea_ship.model)
    np.testing.assert_array_equal(pos, [x[Y], x[PHI], x[PSI], x[ALPHA], x[DELTA]])
    np.testing.assert_allclose(vel, [x[0], x[1], x[2], xdot[ALPHA], x[DELTA_DOT]], rtol=1e-15, atol=0)
    assert vel[3] < 0.0
    pos[0] = 99.0
    assert x[Y] != 99.0  # the arrays are copies: the plant may edit them


def test_cruise_fin_rate_is_eq10_under_the_command_in_force(sea_ship):
    x = _random_cruise_state(sea_ship, np.random.default_rng(5))
    x[ALPHA] = 5.0 * DEG
    for command in (12.0 * DEG, -40.0 * DEG):  # within the limit, and beyond it (clipped to 20 deg)
        _, vel = sea_ship.joint_state(1.0, x, np.array([command, 0.0]))
        xdot = derivatives(1.0, x, PlantInput(alpha_c=command, delta_c=0.0), sea_ship.model)
        assert vel[3] == pytest.approx(xdot[ALPHA], rel=1e-15)
    assert sea_ship.joint_state(1.0, x, np.array([12.0 * DEG, 0.0]))[1][3] == pytest.approx(7.0 * DEG / 0.5)


def test_fast_step_builds_for_a_zero_speed_ship():
    ship = load_cruise_ship(speed_kn=0.0)
    fs = FastStep.build(ship.model, None)
    assert not fs.pod.active
    x = ship.initial_state(0.0)
    x[PHI] = 5.0 * DEG
    np.testing.assert_allclose(ship.step(0.0, x, np.zeros(2)), ship.step_reference(0.0, x, np.zeros(2)), rtol=1e-11, atol=1e-16)
