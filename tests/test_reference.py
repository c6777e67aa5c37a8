"""Rate-limited course reference model (beyond paper 1)."""

import numpy as np
import pytest

from ship_autopilot.reference import DEG_PER_MIN, TurnRateReference, reference_step, reference_trajectory
from ship_base.config import ConfigError, load

REF = TurnRateReference(max_rate=60 * DEG_PER_MIN, time_constant=20.0)


def test_closed_form_ramp_then_exponential():
    t = np.arange(0.0, 400.0, 0.1)
    psi, r = reference_trajectory(REF, 0.0, np.radians(50.0), t)
    assert np.all(np.abs(r) <= REF.max_rate + 1e-15)
    knee = REF.max_rate * REF.time_constant  # 20 deg at 1 deg/s and 20 s
    t_sw = (np.radians(50.0) - knee) / REF.max_rate  # 30 s
    assert t_sw == pytest.approx(30.0)
    assert psi[t == 15.0][0] == pytest.approx(np.radians(15.0))
    assert np.radians(50.0) - psi[np.isclose(t, 50.0)][0] == pytest.approx(knee * np.exp(-1.0))
    assert np.max(np.abs(np.diff(r))) < 1e-3 * REF.max_rate * 10  # rate continuous at the switch
    assert np.all(np.diff(psi) >= 0) and psi[-1] <= np.radians(50.0)
    # integrating the rate gives the heading
    assert np.allclose(np.cumsum(r[:-1]) * 0.1, psi[1:], atol=np.radians(0.06))


def test_small_change_is_pure_exponential_and_negative_change_mirrors():
    t = np.array([0.0, 20.0])
    psi, r = reference_trajectory(REF, 0.0, np.radians(5.0), t)
    assert psi[1] == pytest.approx(np.radians(5.0) * (1 - np.exp(-1.0)))
    psi_n, r_n = reference_trajectory(REF, 0.0, np.radians(-5.0), t)
    assert np.allclose(psi_n, -psi) and np.allclose(r_n, -r)


def test_step_function_follows_closed_form():
    dt, n = 0.1, 3000
    x = np.zeros(2)
    target = np.radians([50.0, -5.0])
    for _ in range(n):
        x, rate = reference_step(REF, x, target, dt)
        assert np.all(np.abs(rate) <= REF.max_rate + 1e-15)
    psi, _ = reference_trajectory(REF, np.zeros(2), target, np.array([n * dt]))
    assert np.allclose(x, psi[:, 0], atol=1e-6)


def test_validation():
    with pytest.raises(ValueError, match="5..500 deg/min"):
        TurnRateReference(max_rate=1000 * DEG_PER_MIN)
    with pytest.raises(ValueError, match="positive"):
        TurnRateReference(max_rate=60 * DEG_PER_MIN, time_constant=0.0)
    with pytest.raises(ValueError, match=">= 0"):
        reference_trajectory(REF, 0.0, 1.0, np.array([-1.0]))
    ref = load(TurnRateReference, {"max_rate_deg_min": 120.0, "time_constant_s": 10.0}, "test")
    assert ref.max_rate == pytest.approx(2 * np.pi / 180)
    with pytest.raises(ConfigError):
        load(TurnRateReference, {"max_rate_deg_min": 1.0}, "test")


ACC = TurnRateReference(max_rate=20 * DEG_PER_MIN, time_constant=20.0, max_accel=np.radians(0.01))


def test_acceleration_limited_turn_ramps_its_rate_and_stops_on_the_course():
    t = np.arange(0.0, 400.0, 0.1)
    psi, r = reference_trajectory(ACC, 0.0, np.radians(30.0), t)
    accel = np.diff(r) / 0.1
    assert np.max(np.abs(accel)) <= np.radians(0.01) * (1 + 1e-9)  # no step in the rate, so no kick of the feed-forward
    assert r[0] == 0.0 and np.max(r) <= ACC.max_rate + 1e-15
    assert np.max(r) == pytest.approx(ACC.max_rate, rel=1e-6)  # the 20 deg/min cruise is reached on a 30 deg change
    assert np.max(psi) <= np.radians(30.0) + 1e-12 and psi[-1] == pytest.approx(np.radians(30.0), abs=np.radians(0.01))
    # ramp up: 0.33 deg/s at 0.01 deg/s^2 takes 33 s and covers 0.5 a t^2 = 5.6 deg
    assert np.degrees(psi[t == 30.0][0]) == pytest.approx(0.5 * 0.01 * 30.0**2, rel=0.02)
    psi_n, r_n = reference_trajectory(ACC, 0.0, np.radians(-30.0), t)
    assert np.allclose(psi_n, -psi) and np.allclose(r_n, -r)


def test_acceleration_limited_step_is_the_trajectory_the_tuner_uses():
    rate, psi = 0.0, 0.0
    t = np.arange(0.0, 100.0, 0.1)
    ref_psi, ref_rate = reference_trajectory(ACC, 0.0, np.radians(12.0), t)
    for k in range(t.size):
        assert (psi, rate) == (pytest.approx(ref_psi[k], abs=0), pytest.approx(ref_rate[k], abs=0))
        psi, rate = (float(v) for v in reference_step(ACC, psi, np.radians(12.0), 0.1, rate))
    with pytest.raises(ValueError, match="uniform times from 0"):
        reference_trajectory(ACC, 0.0, 1.0, np.array([0.5, 1.0]))
