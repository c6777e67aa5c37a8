"""The ore-carrier plant against closed forms: Nomoto step, servo lag, rate limit, backlash, gyro."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ship_sim import ore_carrier as oc
from ship_sim.yaw_disturbance import YawDisturbance


def _no_gear(params: oc.OreCarrierParams, **changes) -> oc.OreCarrierParams:
    gear = dataclasses.replace(params.steering, backlash=0.0, rate_limit=10.0, **changes)
    return dataclasses.replace(params, steering=gear)


def _run(params, x, delta_c, n, r_d=0.0):
    out = np.empty((n + 1,) + x.shape)
    out[0] = x
    for k in range(n):
        x = oc.step(k * params.sample_period, x, delta_c, r_d, params)
        out[k + 1] = x
    return out


def test_dimensional_coefficients(ore_carrier):
    p = ore_carrier.params
    assert p.time_scale == pytest.approx(300.0 / 7.0)
    assert p.T1 == pytest.approx(6.86 * 300 / 7) and p.K == pytest.approx(2.48 * 7 / 300)


def test_nomoto_step_response_matches_closed_form(ore_carrier):
    """Rudder held at delta0 (servo at rest on it): r(t) = K d0 [1 - (T1-T3)/(T1-T2) e^-t/T1 - (T2-T3)/(T2-T1) e^-t/T2]."""
    p = ore_carrier.params
    d0 = math.radians(10.0)
    x0 = oc.initial_state(p, rudder=d0)
    traj = _run(p, x0, d0, 3000)
    t = np.arange(3001) * p.sample_period
    T1, T2, T3, K = p.T1, p.T2, p.T3, p.K
    r_exact = K * d0 * (1 - (T1 - T3) / (T1 - T2) * np.exp(-t / T1) - (T2 - T3) / (T2 - T1) * np.exp(-t / T2))
    r_model = oc.yaw_rate(traj, p)
    assert np.max(np.abs(r_model - r_exact)) < 1e-9 * K * d0 + 1e-12
    psi_exact = K * d0 * (t - (T1 - T3) * T1 / (T1 - T2) * (1 - np.exp(-t / T1)) - (T2 - T3) * T2 / (T2 - T1) * (1 - np.exp(-t / T2)))
    assert np.max(np.abs(traj[:, oc.PSI] - psi_exact)) < 1e-7


def test_servo_is_a_first_order_lag_below_the_rate_limit(ore_carrier):
    p = ore_carrier.params
    step = math.radians(5.0)  # initial rate 5/2.5 = 2 deg/s < 3 deg/s: the lag never saturates
    p = dataclasses.replace(p, steering=dataclasses.replace(p.steering, backlash=0.0))
    traj = _run(p, oc.initial_state(p), step, 200)
    t = np.arange(201) * p.sample_period
    exact = step * (1 - np.exp(-t / p.steering.time_constant))
    assert np.max(np.abs(traj[:, oc.DELTA] - exact)) < 1e-8


def test_rate_limit_then_lag(ore_carrier):
    """35 deg hard over: the rudder slews at 3 deg/s until within T_E * rate of the target, then lags."""
    p = dataclasses.replace(ore_carrier.params, steering=dataclasses.replace(ore_carrier.params.steering, backlash=0.0))
    target, rate, te = math.radians(35.0), p.steering.rate_limit, p.steering.time_constant
    traj = _run(p, oc.initial_state(p), target, 300)
    t = np.arange(301) * p.sample_period
    t_switch = (target - rate * te) / rate  # error = rate * T_E: the lag takes over
    slewing = t < t_switch - 0.2
    assert np.allclose(traj[slewing, oc.DELTA], rate * t[slewing], atol=1e-9)
    tail = t > t_switch + 0.2
    exact = target - rate * te * np.exp(-(t[tail] - t_switch) / te)
    assert np.max(np.abs(traj[tail, oc.DELTA] - exact)) < 1e-4
    assert np.max(np.diff(traj[:, oc.DELTA])) <= rate * p.sample_period + 1e-12


def test_command_is_clipped_to_the_rudder_limit(ore_carrier):
    p = ore_carrier.params
    traj = _run(p, oc.initial_state(p), math.radians(80.0), 400)
    assert traj[-1, oc.DELTA] == pytest.approx(p.steering.angle_limit - 0.5 * p.steering.backlash, abs=1e-6)


def test_backlash_dead_band():
    width = math.radians(1.0)
    out = oc.backlash(np.array(0.0), np.array(math.radians(0.4)), width)
    assert out == 0.0  # inside the half-width 0.5 deg: no motion
    out = oc.backlash(np.array(0.0), np.array(math.radians(2.0)), width)
    assert out == pytest.approx(math.radians(1.5))  # follows at half the width
    back = oc.backlash(out, np.array(math.radians(1.2)), width)
    assert back == out  # reversal within the play: stays
    back = oc.backlash(out, np.array(math.radians(0.0)), width)
    assert back == pytest.approx(math.radians(0.5))


def test_backlash_in_the_loop_holds_small_commands(ore_carrier):
    p = ore_carrier.params
    traj = _run(p, oc.initial_state(p), math.radians(0.45), 100)
    assert np.all(traj[:, oc.DELTA] == 0.0)


def test_gyro_integrates_yaw_rate_plus_disturbance(ore_carrier):
    p = ore_carrier.params
    r_d = math.radians(0.1)
    traj = _run(p, oc.initial_state(p), 0.0, 100, r_d=r_d)
    assert traj[-1, oc.PSI] == pytest.approx(r_d * 100 * p.sample_period, rel=1e-12)


def test_vectorised_step_equals_one_by_one(ore_carrier):
    p = ore_carrier.params
    rng = np.random.default_rng(3)
    x = np.stack([oc.initial_state(p, heading=h) for h in rng.uniform(-1, 1, 7)])
    cmd = rng.uniform(-0.5, 0.5, 7)
    batch = oc.step(0.0, x, cmd, 0.0, p)
    single = np.stack([oc.step(0.0, x[i], cmd[i], 0.0, p) for i in range(7)])
    assert np.array_equal(batch, single)


def test_disturbance_is_seeded_and_has_the_requested_std():
    dist = YawDisturbance(std=math.radians(0.05), correlation_time=20.0, components=400)
    a, b, c = dist.realise(1), dist.realise(1), dist.realise(2)
    t = np.linspace(0, 2000, 7)
    assert np.array_equal(a(t), b(t)) and not np.array_equal(a(t), c(t))
    assert math.sqrt(a.variance) == pytest.approx(math.radians(0.05), rel=0.02)
    samples = a(np.arange(0, 200000, 5.0))
    assert np.std(samples) == pytest.approx(math.radians(0.05), rel=0.15)
