"""The autopilot through its instruments and the wave filter, ROS-free (ship_autopilot.heading_filter, ship_bridge.sensor_loop).

The headline of issue 23: with 0.05 deg/s of white noise on the rate of turn, the ore carrier's PD
(kd 653 s) puts its steering gear on the 3 deg/s rate limit 81 % of the time; through the wave filter
at most 5 %, with the heading error RMS no worse than 0.06 deg, in paper 1's disturbance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ship_autopilot.core import AutopilotCore
from ship_autopilot.heading_filter import HeadingFilter, WaveFilterSettings, build_filter, sea_peak_frequency
from ship_autopilot.pd import load_gains
from ship_autopilot.supervision import AutopilotConfig
from ship_base.config import load_file, resolve
from ship_base.units import DEG, NS
from ship_bridge.sensor_loop import Case, reversals, run_case
from ship_sensors.suite import IDEAL, AngleErrors, HeadingSensor, RateOfTurnErrors, RateOfTurnSensor, SensorSuite
from ship_sensors.wave_filter import WaveFilter, first_order_time_constant
from ship_sim.cruise.params import WavesConfig
from ship_sim.vessel import vessel_info

KEEPING = dict(vessel="ore_carrier", duration_s=400.0, setpoints=[dict(time_s=0.0, course_deg=0.0)],
               yaw_disturbance=dict(std_deg_s=0.01, correlation_time_s=20.0))
NOISY = SensorSuite(heading=HeadingSensor(heading=AngleErrors(noise_std=0.05 * DEG, resolution=0.1 * DEG)),
                    rate_of_turn=RateOfTurnSensor(rate=RateOfTurnErrors(noise_std=0.05 * DEG)))


def test_headline_the_filter_takes_the_steering_gear_off_its_rate_limit():
    raw = run_case(Case(KEEPING, suite=NOISY), seed=1)
    filtered = run_case(Case(KEEPING, suite=NOISY, filtered=True), seed=1)
    assert raw["rate_limit_fraction"] > 0.5  # the 81 %: the case the filter is for
    assert filtered["rate_limit_fraction"] <= 0.05
    assert filtered["heading_error_rms_deg"] <= 0.06
    assert filtered["steering_rate_rms_deg_s"] < 0.5 * raw["steering_rate_rms_deg_s"]


def test_exact_instruments_steer_as_the_truth_does_bit_for_bit():
    short = {**KEEPING, "duration_s": 200.0}
    truth = run_case(Case(short), seed=2)
    assert run_case(Case(short, suite=IDEAL), seed=2) == truth


def _core(heading_filter=None) -> AutopilotCore:
    info = vessel_info("ore_carrier")
    return AutopilotCore(load_gains("default"), info.steering_limit, AutopilotConfig(), info.sample_period, heading_filter=heading_filter)


def test_measured_without_a_filter_is_the_state_on_the_instruments_last_values():
    a, b = _core(), _core()
    assert a.measured(0, None, 0.001, steering=0.0).command == 0.0 and a.rejected == 0  # no heading yet: the held command
    for k, (psi, r) in enumerate([(0.01, 0.001), (6.27, -0.002), (0.02, 0.0005)], start=1):
        assert a.measured(k * NS // 10, psi, r, steering=0.0) == b.state(k * NS // 10, psi, r)
    assert a.measured(4 * NS // 10, None, 0.003, steering=0.0) == b.state(4 * NS // 10, 0.02, 0.003)  # the compass's last value


def _filter() -> WaveFilter:
    p = vessel_info("ore_carrier").params
    return WaveFilter(WaveFilterSettings(gain=p.K, time_constant=first_order_time_constant(p.T1, p.T2, p.T3), peak_period=9.7)
                      .params(p.sample_period, 0.1 * DEG, 0.05 * DEG))


def test_the_filter_predicts_through_a_missed_period_with_the_steering_angle_it_had():
    wf = _filter()
    hf = HeadingFilter(wf)
    period = int(round(wf.params.sample_period * NS))
    assert hf.measure(0, None, 0.001, 0.0) is None  # no heading yet: no estimate
    hf.measure(0, 0.1, 0.001, steering=0.02)
    got = hf.measure(2 * period, 0.1005, None, steering=0.0)  # one state missed, no new rate
    est = wf.update(wf.start(0.1, 0.001), 0.1, 0.001)
    est = wf.update(wf.predict(wf.predict(est, 0.02), 0.02), 0.1005, None)
    assert got == (float(wf.heading(est)), float(wf.yaw_rate(est)))
    assert hf.measure(2 * period, 0.5, 0.5, 0.0) == got  # a stamp not after the last changes nothing


def test_the_compass_through_north_gives_a_continuous_estimate():
    hf = HeadingFilter(_filter())
    period = int(round(0.1 * NS))
    seen = [hf.measure(k * period, (2 * math.pi - 0.002 + 0.001 * k) % (2 * math.pi), 0.01, 0.0)[0] for k in range(5)]
    assert np.all(np.abs(np.diff(seen)) < 0.01)


def test_the_sea_at_encounter():
    beam = WavesConfig(kind="irregular", modal_period=9.7, direction=90 * DEG)
    head = WavesConfig(kind="irregular", modal_period=9.7, direction=180 * DEG)
    assert sea_peak_frequency(beam, 11.8) == pytest.approx(2 * math.pi / 9.7)
    w = 2 * math.pi / 9.7
    assert sea_peak_frequency(head, 11.8) == pytest.approx(w + w**2 * 11.8 / 9.81)
    assert sea_peak_frequency(None, 11.8) is None


def test_the_ore_carriers_filter_has_its_nomoto_model():
    p = vessel_info("ore_carrier").params
    for name in ("default", "ore_track"):
        settings = load_file(AutopilotConfig, resolve(name, "autopilot")).wave_filter
        assert settings.gain == pytest.approx(p.K, rel=1e-3)
        assert settings.time_constant == pytest.approx(first_order_time_constant(p.T1, p.T2, p.T3), rel=1e-3)
    assert build_filter(None, IDEAL, 0.1) is None


def test_reversals_count_turning_points_beyond_the_hysteresis():
    t = np.linspace(0.0, 10.0, 1001)
    assert reversals(np.radians(np.sin(2 * np.pi * t))) == 20
    assert reversals(np.radians(0.04 * np.sin(2 * np.pi * t))) == 0  # moves below 0.1 deg are no reversals
    assert reversals(np.zeros(5)) == 0


def test_a_frozen_compass_is_caught_and_the_rate_of_turn_holds_the_ship():
    """The gyro freezes at 50 s (it still sends valid data); a 30 deg course change is ordered at 60 s."""
    from dataclasses import replace

    from ship_bridge.sensor_loop import case_loop, sail
    from ship_sensors.suite import load_suite

    suite = load_suite("ore_carrier")
    suite = replace(suite, heading=replace(suite.heading, frozen_from=50.0))
    turn = dict(vessel="ore_carrier", duration_s=300.0, setpoints=[dict(time_s=0.0, course_deg=0.0), dict(time_s=60.0, course_deg=30.0)])
    final = {}
    for monitored in (True, False):
        sc, vessel, info, autopilot, instruments, wave = case_loop(Case(turn, suite=suite, filtered=True), seed=4)
        if not monitored:
            autopilot.heading_filter.monitor = None
        record = sail(sc, vessel, info, autopilot, instruments, wave)
        final[monitored] = math.degrees(record.heading[-1])
        if monitored:
            assert autopilot.panel.raised_count.get("heading_monitor") == 1 and autopilot.panel.is_active("heading_monitor")
            assert "steering on the rate of turn" in autopilot.panel.active["heading_monitor"].message
    assert abs(final[True] - 30.0) < 2.0  # on the rate of turn's integral the ship makes the new course
    assert abs(final[False] - 30.0) > 30.0  # on the frozen compass it would turn on and on


def test_a_lost_compass_raises_the_heading_monitor_and_the_rate_of_turn_steers():
    hf = HeadingFilter(_filter())
    core = _core(hf)
    period = int(round(0.1 * NS))
    for k in range(10):
        core.measured(k * period, 0.1, 0.0, 0.0)
    assert not core.panel.is_active("heading_monitor")
    for k in range(10, 40):  # 3 s without a compass value (gyro_timeout 2 s)
        reply = core.measured(k * period, None, 0.001, 0.0)
    assert core.panel.is_active("heading_monitor") and "no compass heading" in core.panel.active["heading_monitor"].message
    assert reply.command != 0.0  # the rate of turn still steers (not midships, as without instruments)
    core.measured(40 * period, 0.1 + 30 * 0.1 * 0.001, 0.001, 0.0)
    assert not core.panel.is_active("heading_monitor")
