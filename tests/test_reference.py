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
