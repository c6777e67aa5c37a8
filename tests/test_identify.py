"""Nomoto identification from a zigzag (ship_autopilot.identify) and the zigzag's law (ship_autopilot.zigzag)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lsim

from ship_autopilot.identify import FitLimits, IdentificationRefused, ManoeuvreRecord, Nomoto, identify_nomoto, simulate_nomoto
from ship_autopilot.zigzag import Zigzag, ZigzagSpec, sail_zigzag, zigzag_figures
from ship_base.units import DEG
from ship_sim.yaw_disturbance import YawDisturbance
from ship_sim.vessel import VesselContext, load_vessel, vessel_info

ORE = vessel_info("ore_carrier")
TEN = ZigzagSpec(10 * DEG, 10 * DEG, reversals=5)


@pytest.fixture(scope="module")
def calm():
    vessel = load_vessel(ORE)
    return vessel, sail_zigzag(vessel, TEN)


def _record(run, dt=0.1) -> ManoeuvreRecord:
    return ManoeuvreRecord(dt, run.heading, run.yaw_rate, run.rudder)


def _truth(vessel) -> tuple[float, float]:
    p = vessel.params
    return p.K, p.T1 + p.T2 - p.T3


def test_first_order_step_is_the_closed_form():
    dt, K, T, offset = 0.1, 0.05, 80.0, 0.01
    t = np.arange(2000) * dt
    r, psi = simulate_nomoto(dt, np.full(len(t), 0.1), Nomoto(K, T, offset=offset), psi0=0.2)
    u = 0.1 + offset
    np.testing.assert_allclose(r, K * u * (1.0 - np.exp(-t / T)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(psi, 0.2 + K * u * (t - T * (1.0 - np.exp(-t / T))), rtol=0, atol=1e-6)  # trapezoidal heading


def test_second_order_response_is_scipys_for_a_held_rudder():
    dt = 0.1
    model = Nomoto(K=0.058, T1=294.0, T2=15.0, T3=33.4)
    rudder = np.repeat(np.random.default_rng(3).uniform(-0.2, 0.2, 40), 50)  # held 5 s each
    t = np.arange(len(rudder)) * dt
    num, den = model.transfer()
    _, expected, _ = lsim((num, den), rudder, t, interp=False)  # zero-order hold
    np.testing.assert_allclose(simulate_nomoto(dt, rudder, model)[0], expected, rtol=0, atol=1e-9)


def test_the_law_reverses_at_b_and_the_figures_read_the_overshoots():
    spec = ZigzagSpec(10 * DEG, 10 * DEG, reversals=2)
    t = np.arange(0.0, 400.0, 0.5)
    heading = 0.3 + 15 * DEG * np.sin(2 * math.pi * t / 200.0)  # peaks 5 deg beyond b each side
    law = Zigzag(spec, base=0.3)
    orders = [law.command(ti, h) for ti, h in zip(t, heading)]
    assert orders[0] == 10 * DEG and law.done and len(law.reversal_times) == 2
    first = law.reversal_times[0]
    assert math.isclose(first, 200.0 / (2 * math.pi) * math.asin(10 / 15), abs_tol=0.5)  # where the heading is b off
    assert all(o == -10 * DEG for ti, o in zip(t, orders) if first <= ti < law.reversal_times[1])
    figures = zigzag_figures(t, heading, 0.3, spec, law.reversal_times)
    np.testing.assert_allclose(figures.overshoots, [5 * DEG, 5 * DEG], atol=1e-4)


def test_a_calm_zigzag_gives_the_ore_carriers_k_and_t_within_one_percent(calm):
    vessel, run = calm
    fit = identify_nomoto(_record(run))
    K, T = _truth(vessel)
    assert abs(fit.model.K / K - 1) < 0.01 and abs(fit.model.T / T - 1) < 0.01, fit.summary()
    assert fit.fit_rate > 99.0 and abs(fit.model.offset) < 0.01 * DEG and fit.reversals == 5


def test_a_first_order_fit_finds_only_k_over_t_on_this_ship(calm):
    # the zigzag's period (some 600 s) is far above the corner of T (275 s): a first-order fit is off by a third
    vessel, run = calm
    first = identify_nomoto(_record(run), order=1)
    K, T = _truth(vessel)
    assert first.model.K < 0.8 * K and first.model.T < 0.8 * T and first.fit_rate < 95.0
    assert abs((first.model.K / first.model.T) / (K / T) - 1) < 0.15


def test_in_paper_1s_disturbance_a_longer_zigzag_is_within_fifteen_percent():
    disturbance = YawDisturbance(std=0.01 * DEG, correlation_time=20.0)
    vessel = load_vessel(ORE, VesselContext(seed=2, yaw_disturbance=disturbance))
    run = sail_zigzag(vessel, ZigzagSpec(10 * DEG, 10 * DEG, reversals=9))
    fit = identify_nomoto(_record(run))
    K, T = _truth(vessel)
    assert abs(fit.model.K / K - 1) < 0.15 and abs(fit.model.T / T - 1) < 0.15, fit.summary()
    assert 0.0 < fit.se_T < 0.15 * fit.model.T  # the reported spread, not zero


def test_a_record_that_cannot_support_the_model_is_refused(calm):
    vessel, run = calm
    cut = int(np.searchsorted(run.t, run.reversal_times[1]))
    with pytest.raises(IdentificationRefused, match=r"too_short.*reversals") as short:
        identify_nomoto(ManoeuvreRecord(0.1, run.heading[:cut], run.yaw_rate[:cut], run.rudder[:cut]))
    assert short.value.reason == "too_short"
    with pytest.raises(IdentificationRefused, match=r"saturated.*at its limit"):
        identify_nomoto(_record(run), limits=FitLimits(rudder_limit=9.5 * DEG))  # the rudder sits at 9.5 deg
    noisy = run.yaw_rate + np.random.default_rng(1).normal(0.0, 0.3 * DEG, len(run.t))
    with pytest.raises(IdentificationRefused, match=r"too_noisy.*fit"):
        identify_nomoto(ManoeuvreRecord(0.1, run.heading, noisy, run.rudder))
    with pytest.raises(ValueError, match="NaN"):
        ManoeuvreRecord(0.1, run.heading, np.where(run.t > 5, run.yaw_rate, np.nan), run.rudder)
