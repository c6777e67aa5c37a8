"""PD law (eq. 4), step-response metrics and the energy-loss index (eq. 5) against closed forms."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ship_autopilot.closed_loop import simulate
from ship_autopilot.metrics import energy_loss_index, step_metrics
from ship_autopilot.pd import load_gains, pd_rudder_command
from ship_base.config import ConfigError
from ship_base.units import wrap_to_pi
from ship_sim.ore_carrier import EnergyLossCoefficients

COEFFS = EnergyLossCoefficients(a_vv=0.0282, a_rr=0.8290, a_dd=0.1316)


@pytest.mark.parametrize("angle, wrapped", [(0.0, 0.0), (math.pi / 2, math.pi / 2), (3 * math.pi / 2, -math.pi / 2), (-3 * math.pi, -math.pi), (2 * math.pi + 0.1, 0.1)])
def test_wrap_to_pi(angle, wrapped):
    assert wrap_to_pi(angle) == pytest.approx(wrapped)


def test_pd_takes_the_shortest_way_and_clips():
    # heading 350 deg, setpoint 10 deg: error -20 deg, so starboard rudder (positive)
    cmd = pd_rudder_command(math.radians(350), math.radians(10), 0.0, kp=1.0, kd=0.0, rudder_limit=math.radians(35))
    assert cmd == pytest.approx(math.radians(20))
    cmd = pd_rudder_command(0.0, math.radians(90), 0.0, kp=2.0, kd=0.0, rudder_limit=math.radians(35))
    assert cmd == pytest.approx(math.radians(35))
    # derivative term opposes the yaw rate: eq. 4 delta* = -Kp e - Kd psi_dot
    cmd = pd_rudder_command(0.0, 0.0, 0.01, kp=1.0, kd=10.0, rudder_limit=1.0)
    assert cmd == pytest.approx(-0.1)


def test_metrics_of_a_first_order_response():
    """psi = A (1 - e^{-t/tau}): rise 10-90 % = tau ln 9, delay = tau ln 2, settling 2 % = tau ln 50, no overshoot."""
    tau, change = 40.0, math.radians(30)
    t = np.arange(0, 600.0, 0.01)
    psi = change * (1 - np.exp(-t / tau))
    r = change / tau * np.exp(-t / tau)
    m = step_metrics(t, psi, r, np.zeros_like(t), 0.0, change, 0.0, 42.86, COEFFS)
    assert m.overshoot == 0.0
    assert m.rise_time == pytest.approx(tau * math.log(9), abs=0.02)
    assert m.delay_time == pytest.approx(tau * math.log(2), abs=0.02)
    assert m.settling_time == pytest.approx(tau * math.log(50), abs=0.02)
    assert abs(m.steady_state_error) < 1e-6
    m0 = step_metrics(t, psi, r, np.zeros_like(t), 0.0, change, 0.0, 42.86, COEFFS, rise_low=0.0, rise_high=0.99)
    assert m0.rise_time == pytest.approx(tau * math.log(100), abs=0.02)


def test_metrics_of_an_underdamped_response_and_a_turn_to_port():
    zeta, wn, change = 0.5, 0.05, math.radians(-50)
    t = np.arange(0, 800.0, 0.05)
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    start = math.radians(30)
    m = step_metrics(t, start + change * y, np.zeros_like(t), np.zeros_like(t), start, start + change, 0.0, 42.86, COEFFS)
    mp = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert m.overshoot == pytest.approx(abs(change) * mp, rel=1e-3)


def test_metrics_reject_zero_change():
    t = np.arange(10.0)
    with pytest.raises(ValueError, match="course change of zero"):
        step_metrics(t, t * 0, t * 0, t * 0, 0.3, 0.3, 0.0, 1.0, COEFFS)


def test_energy_loss_index_on_constant_signals():
    e, r, d, ts = 0.1, 0.002, 0.05, 40.0
    n = 50
    j = energy_loss_index(np.full(n, e), np.full(n, r), np.full(n, d), ts, COEFFS)
    expected = 0.5 * e**2 + (0.8290 / 0.0282) * (r * ts) ** 2 + (0.1316 / 0.0282) * d**2
    assert j == pytest.approx(expected)
    assert 0.8290 / 0.0282 == pytest.approx(29.40, abs=0.01)  # the paper rounds this ratio to 29.35 (eq. 9)


def test_closed_loop_without_backlash_has_zero_steady_state_error(ore_carrier):
    """Type-1 loop (the ship integrates yaw rate): a PD reaches the setpoint exactly once the play is gone."""
    p = ore_carrier.params
    vessel = dataclasses.replace(ore_carrier, params=dataclasses.replace(p, steering=dataclasses.replace(p.steering, backlash=0.0)))
    tr = simulate(vessel, 16.0, 700.0, [(0.0, math.radians(30))], 1500.0)
    assert tr.heading[-1] == pytest.approx(math.radians(30), abs=1e-6)


def test_backlash_leaves_a_small_offset(ore_carrier):
    tr = simulate(ore_carrier, 16.0, 700.0, [(0.0, math.radians(30))], 1500.0)
    offset = abs(tr.heading[-1] - math.radians(30))
    assert 1e-5 < offset < math.radians(0.5) / 16.0 * 1.01  # bounded by half the play over Kp


def test_vectorised_closed_loop_equals_one_by_one(ore_carrier):
    kp = np.array([2.0, 16.0, 40.0])
    kd = np.array([80.0, 700.0, 1500.0])
    batch = simulate(ore_carrier, kp, kd, [(0.0, math.radians(30))], 300.0)
    for i in range(3):
        one = simulate(ore_carrier, kp[i], kd[i], [(0.0, math.radians(30))], 300.0)
        np.testing.assert_allclose(batch.heading[i], one.heading, rtol=0, atol=1e-12)  # SIMD rounding only


def test_default_gains_meet_the_paper_constraints(ore_carrier):
    p = ore_carrier.params
    g = load_gains("default")
    tr = simulate(ore_carrier, g.kp, g.kd, [(0.0, math.radians(30))], 600.0)
    m = step_metrics(tr.t, tr.heading, tr.yaw_rate, tr.rudder, 0.0, math.radians(30), 0.0, p.time_scale, p.energy_loss)
    assert m.overshoot < math.radians(0.01) and m.rise_time <= 100.0 and m.settling_time <= 240.0


def test_gains_file_errors(tmp_path):
    f = tmp_path / "g.yaml"
    f.write_text("gains: {kp: -1, kd_s: 3}\n")
    with pytest.raises(ConfigError, match=r"gains\.kp: expected a non-negative proportional gain"):
        load_gains(f)
    with pytest.raises(ConfigError, match="unknown gain 'nope'"):
        load_gains("nope")
