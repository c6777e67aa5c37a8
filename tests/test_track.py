"""Track control (ship_autopilot.track) and the position kinematics it steers (ship_sim.position)."""

import math

import numpy as np
import pytest

from ship_autopilot.track import (INTEGRAL_BAND, LosParams, Route, TrackAlarm, TrackError, TrackLimits, TrackPilot, check_route, cross_track,
                                  heading_setpoint, ilos_rate, los_course, wheel_over_distance)
from ship_base.config import ConfigError, load
from ship_base.units import DEG, DEG_PER_MIN, KNOT, wrap_to_pi
from ship_sim.integrate import rk4_step
from ship_sim.position import Current, course_speed_over_ground, derivatives, position_rate

U = 7.0  # speed through the water [m/s]
R_TURN = 20 * DEG_PER_MIN  # the cruise ship's planned rate of turn
CALM = Current()
LIMITS = TrackLimits()


def sail(route, params, current=CALM, t_end=3600.0, lag=20.0, crab=False, pos=(0.0, 0.0), dt=1.0, limits=LIMITS):
    """A kinematic ship: heading follows the setpoint as a first-order lag (``lag`` s), at most R_TURN, at U through the water.

    Returns the pilot, the decisions and the positions (before each update's step).
    """
    pilot = TrackPilot(route, params, limits)
    north, east, psi = pos[0], pos[1], 0.0
    decisions, positions = [], []
    for k in range(int(t_end / dt)):
        cog, sog = course_speed_over_ground(psi, U, 0.0, current)
        d = pilot.update(k * dt, north, east, float(cog), float(sog), dt)
        psi_d = heading_setpoint(d.course_setpoint, float(cog), psi) if crab else d.course_setpoint
        decisions.append(d)
        positions.append((north, east))
        north, east = rk4_step(derivatives, k * dt, np.array([north, east]), (psi, U, 0.0), current, dt)
        psi += dt * float(np.clip(wrap_to_pi(psi_d - psi) / lag, -R_TURN, R_TURN))
    return pilot, decisions, np.array(positions)


# ---- position kinematics -------------------------------------------------------------------
def test_position_rate_closed_forms():
    assert position_rate(0.0, 5.0, 0.0) == pytest.approx((5.0, 0.0))
    # sway is positive to starboard: heading east, starboard is south
    assert position_rate(math.pi / 2, 0.0, 1.0) == pytest.approx((-1.0, 0.0), abs=1e-15)
    assert position_rate(math.pi, 2.0, 1.0) == pytest.approx((-2.0, -1.0), abs=1e-15)
    cog, sog = course_speed_over_ground(math.pi / 2, 5.0, 0.0, Current(1.0, math.pi))  # current sets south
    assert sog == pytest.approx(math.hypot(5.0, 1.0))
    assert cog == pytest.approx(math.pi / 2 + math.atan(1.0 / 5.0))  # set to starboard of the heading
    assert course_speed_over_ground(0.0, 1.0, 0.0, Current(2.0, math.pi))[0] == pytest.approx(math.pi)  # swept astern: cog 180 deg


def test_current_adds_exactly_and_arrays_broadcast():
    rng = np.random.default_rng(11)
    psi, u, v = rng.uniform(-4, 4, 50), rng.uniform(0, 10, 50), rng.uniform(-1, 1, 50)
    current = Current(float(rng.uniform(0, 2)), float(rng.uniform(0, 2 * np.pi)))
    n0, e0 = position_rate(psi, u, v)
    n1, e1 = position_rate(psi, u, v, current)
    assert np.allclose(n1 - n0, current.speed * math.cos(current.direction), rtol=0, atol=1e-14)
    assert np.allclose(e1 - e0, current.speed * math.sin(current.direction), rtol=0, atol=1e-14)
    assert np.allclose(np.hypot(n0, e0), np.hypot(u, v))  # a rotation keeps the speed
    x_dot = derivatives(0.0, np.zeros((50, 2)), (psi, u, v), current)
    assert np.array_equal(x_dot, np.column_stack([n1, e1]))


# ---- geometry ------------------------------------------------------------------------------
def test_cross_track_closed_forms():
    north_going = Route([[0.0, 0.0], [1000.0, 0.0]]).leg(0)
    assert cross_track(north_going, 300.0, 100.0) == pytest.approx((300.0, 100.0))  # east of a north-going leg: starboard, +
    assert cross_track(north_going, -50.0, -20.0) == pytest.approx((-50.0, -20.0))
    leg = Route([[100.0, 200.0], [100.0 + 300.0, 200.0 + 400.0]]).leg(0)  # a 3-4-5 leg, alpha = atan2(4, 3)
    assert leg.length == pytest.approx(500.0) and leg.alpha == pytest.approx(math.atan2(4.0, 3.0))
    # 250 m along it, then 100 m to its right (the right-hand normal is (-sin, cos) = (-0.8, 0.6))
    s, e = cross_track(leg, 100.0 + 250 * 0.6 - 100 * 0.8, 200.0 + 250 * 0.8 + 100 * 0.6)
    assert (s, e) == pytest.approx((250.0, 100.0))
    west_going = Route([[0.0, 0.0], [0.0, -1000.0]]).leg(0)
    assert cross_track(west_going, 100.0, -10.0)[1] == pytest.approx(100.0)  # north of a west-going leg: starboard


def test_los_closed_forms():
    alpha = 30 * DEG
    assert los_course(alpha, 500.0, 500.0) == pytest.approx((alpha - 45 * DEG) % (2 * math.pi))  # e = Delta: 45 deg to port
    assert los_course(alpha, -500.0, 500.0) == pytest.approx(alpha + 45 * DEG)
    assert los_course(alpha, 100.0, 500.0, kappa=2.0, e_int=200.0) == pytest.approx(alpha - 45 * DEG + 2 * math.pi)
    assert los_course(0.0, 0.0, 500.0) == 0.0
    assert ilos_rate(100.0, 0.0, 500.0, 1.0) == pytest.approx(500.0 * 100.0 / (500.0**2 + 100.0**2))
    assert abs(ilos_rate(1e6, 0.0, 500.0, 1.0)) < 1e-3  # saturates far off track: no wind-up
    assert heading_setpoint(10 * DEG, 15 * DEG, 10 * DEG) == pytest.approx(5 * DEG)  # crab 5 deg to starboard: steer 5 deg to port
    assert heading_setpoint(1 * DEG, 359 * DEG, 3 * DEG) == pytest.approx(5 * DEG)  # crab -4 deg, across north


def test_wheel_over_distance_closed_form():
    radius = U / R_TURN
    assert radius == pytest.approx(7.0 * 60 / math.radians(20.0))  # 1203 m
    assert wheel_over_distance(90 * DEG, U, R_TURN, 20.0) == pytest.approx(radius + 140.0)
    assert wheel_over_distance(-60 * DEG, U, R_TURN) == pytest.approx(radius / math.sqrt(3.0))
    assert wheel_over_distance(0.0, U, R_TURN, 20.0) == pytest.approx(140.0)


# ---- the pilot in closed loop --------------------------------------------------------------
def test_ilos_removes_the_steady_cross_track_error_of_a_cross_current():
    """A north-going leg, a 1 kn current setting east, the heading steered to the LOS course (no crab compensation).

    Plain LOS settles where the ship's heading into the current equals the LOS correction:
    atan(e/Delta) = asin(V_c/U), so e = Delta V_c / sqrt(U^2 - V_c^2) = 36.85 m at Delta = 500 m; it
    measures 36.85 m after an hour (38.1 m at its peak). ILOS at kappa = U/4 (critically damped, see the
    module) measures 1e-6 m; the 1 m bound leaves room for other tunings (kappa = 1 m/s: 0.01 m). With
    the measured crab fed back (heading_setpoint) plain LOS is course control and also settles on the track.
    """
    route = Route([[0.0, 0.0], [30_000.0, 0.0]])  # longer than the hour's run: never ends
    current = Current(1 * KNOT, 90 * DEG)
    lookahead = 500.0
    expected = lookahead * current.speed / math.sqrt(U**2 - current.speed**2)
    _, los, _ = sail(route, LosParams(lookahead, 0.0, R_TURN, 20.0), current)
    _, ilos, _ = sail(route, LosParams(lookahead, U / 4, R_TURN, 20.0), current)
    _, crab, _ = sail(route, LosParams(lookahead, 0.0, R_TURN, 20.0), current, crab=True)
    assert los[-1].cross_track == pytest.approx(expected, abs=0.1)  # to starboard: the way the current sets
    assert los[-1].cross_track > 10.0
    assert abs(ilos[-1].cross_track) < 1.0
    assert max(abs(d.cross_track) for d in ilos[-600:]) < 1.0  # settled, not passing through 0
    assert ilos[-1].e_int * U / 4 == pytest.approx(expected, rel=0.01)  # the integral holds the offset LOS lacked
    assert abs(crab[-1].cross_track) < 1.0
    assert not any(d.switched or d.end_of_track or d.cross_track_alarm for d in los + ilos + crab)


def _zigzag(seed=7, n_legs=6, length=5000.0):
    rng = np.random.default_rng(seed)
    turns = rng.uniform(30, 90, n_legs - 1) * np.where(np.arange(n_legs - 1) % 2 == 0, 1, -1) * DEG
    alpha = np.concatenate([[0.0], np.cumsum(turns)])
    steps = length * np.column_stack([np.cos(alpha), np.sin(alpha)])
    return Route(np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])), turns


def test_zigzag_passes_every_waypoint_in_order_and_ends_the_track():
    route, turns = _zigzag()
    lag = 10.0  # planned; this kinematic ship turns at its full rate at once and lags 20 s only on the approach
    params = LosParams(1000.0, 0.0, R_TURN, lag)
    check_route(route, params, U)
    pilot, ds, pos = sail(route, params, t_end=route.n_legs * 5000.0 / U + 600.0, lag=20.0)
    switches = [k for k, d in enumerate(ds) if d.switched]
    assert [ds[k].leg for k in switches] == list(range(1, route.n_legs))  # one leg at a time, in order
    for k, leg in zip(switches, range(1, route.n_legs)):
        # the switch happens at the first sample inside the wheel-over distance of the old leg's end
        d_wo = ds[k - 1].wheel_over_distance
        assert d_wo == pytest.approx(wheel_over_distance(turns[leg - 1], U, R_TURN, lag))  # no current: sog = U
        assert d_wo == pytest.approx(U / R_TURN * math.tan(abs(turns[leg - 1]) / 2) + U * lag)
        old = route.leg(leg - 1)
        assert old.length - cross_track(old, *pos[k])[0] <= d_wo < old.length - cross_track(old, *pos[k - 1])[0]
        assert ds[k].e_int == 0.0 and ds[k - 1].wheel_over_pre_warning and not ds[k].wheel_over_pre_warning
    # the ship turns on (just outside) the planned circle: it passes each corner at about the apex distance
    # R (1/cos(dchi/2) - 1); measured 25-44 m farther out (0 with no planned lag), and never overshoots a new leg
    for k in range(1, route.n_legs):
        apex = U / R_TURN * (1 / math.cos(turns[k - 1] / 2) - 1)
        passing = np.min(np.hypot(*(pos - route.waypoints[k]).T))
        assert apex < passing < apex + 150.0
        side = np.array([-np.sign(turns[k - 1]) * d.cross_track for d in ds if d.leg == k])
        assert side.max() < 10.0
    assert not any(d.cross_track_alarm or d.course_difference_alarm for d in ds)  # turns do not alarm
    finished = [k for k, d in enumerate(ds) if d.finished]
    assert finished and all(d.finished for d in ds[finished[0]:])
    warned = [k for k, d in enumerate(ds) if d.end_of_track]
    assert finished[0] - warned[0] == pytest.approx(120, abs=2)  # the default warning time, at 1 s samples
    assert pilot.panel.active[TrackAlarm.END_OF_TRACK].level == 2  # ERROR once passed
    assert {d.course_setpoint for d in ds[finished[0]:]} == {route.legs[-1].alpha % (2 * math.pi)}  # the last course held


def test_injected_drift_raises_cross_track_within_the_step_and_it_clears():
    route = Route([[0.0, 0.0], [20_000.0, 0.0]])
    pilot = TrackPilot(route, LosParams(500.0, 1.0, R_TURN), TrackLimits(cross_track=100.0))
    for k in range(10):
        d = pilot.update(float(k), 7.0 * k, 0.0, 0.0, U, 1.0)
        assert not d.cross_track_alarm
    pilot.panel.due(10.0)
    d = pilot.update(10.0, 70.0, 300.0, 0.0, U, 1.0)  # the fix jumps 300 m to starboard
    assert d.cross_track == pytest.approx(300.0) and d.cross_track_alarm
    # announced at once; the course over ground, still 0, is also 31 deg off the LOS course now
    assert {(a.name, a.level) for a in pilot.panel.due(10.0)} == {("autopilot/cross_track", 1), ("autopilot/course_difference", 1)}
    d = pilot.update(11.0, 77.0, 99.0, 0.0, U, 1.0)
    assert not d.cross_track_alarm and d.course_difference_alarm  # within 100 m; the course 11 deg off
    assert [(a.name, a.level) for a in pilot.panel.due(11.0)] == [("autopilot/cross_track", 0)]


def test_course_difference_alarm():
    pilot = TrackPilot(Route([[0.0, 0.0], [20_000.0, 0.0]]), LosParams(500.0, 0.0, R_TURN), TrackLimits(course_difference=10 * DEG))
    assert not pilot.update(0.0, 0.0, 0.0, 359 * DEG, U, 1.0).course_difference_alarm  # 1 deg off, across north
    assert pilot.update(1.0, 7.0, 0.0, 12 * DEG, U, 1.0).course_difference_alarm
    assert not pilot.update(2.0, 14.0, 0.0, 9 * DEG, U, 1.0).course_difference_alarm


# ---- validation ----------------------------------------------------------------------------
def test_route_validation():
    with pytest.raises(TrackError, match=r"n >= 2, found shape \(1, 2\)"):
        Route([[0.0, 0.0]])
    with pytest.raises(TrackError, match=r"found shape \(2, 3\)"):
        Route([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    with pytest.raises(TrackError, match="waypoint 1 must be finite"):
        Route([[0.0, 0.0], [np.nan, 1.0], [2.0, 2.0]])
    with pytest.raises(TrackError, match="waypoints 2 and 3 must differ"):
        Route([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0], [1000.0, 1000.0]])
    with pytest.raises(TrackError, match="doubles back .* waypoint 1"):
        Route([[0.0, 0.0], [1000.0, 0.0], [500.0, 0.0]])
    with pytest.raises(TrackError, match=r"leg index must be 0..0, found 1"):
        Route([[0.0, 0.0], [1000.0, 0.0]]).leg(1)
    with pytest.raises(ValueError, match="read-only"):
        Route([[0.0, 0.0], [1000.0, 0.0]]).waypoints[0, 0] = 5.0
    short = Route([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0]])
    with pytest.raises(TrackError, match="turn at waypoint 1 needs 1343 m"):
        check_route(short, LosParams(500.0, 0.0, R_TURN, 20.0), U)
    check_route(short, LosParams(500.0, 0.0, R_TURN, 20.0), 3.0)  # slower, the circle fits


def test_params_and_inputs_validation():
    with pytest.raises(TrackError, match="lookahead: expected a positive distance in m, found 0.0"):
        LosParams(0.0, 0.0, R_TURN)
    with pytest.raises(TrackError, match="integral_gain: expected a gain >= 0 m/s, found -1.0"):
        LosParams(500.0, -1.0, R_TURN)
    with pytest.raises(TrackError, match="turn_rate"):
        LosParams(500.0, 0.0, 0.0)
    with pytest.raises(TrackError, match="wheel_over_lag"):
        LosParams(500.0, 0.0, R_TURN, float("nan"))
    with pytest.raises(TrackError, match="cross_track: expected a positive limit in m, found -5"):
        TrackLimits(cross_track=-5)
    with pytest.raises(ValueError, match="current speed must be a finite speed >= 0 m/s, found -1.0"):
        Current(-1.0, 0.0)
    with pytest.raises(TrackError, match="course change below 180 deg, found 180 deg"):
        wheel_over_distance(math.pi, U, R_TURN)
    with pytest.raises(TrackError, match="positive rate of turn"):
        wheel_over_distance(0.5, U, 0.0)
    pilot = TrackPilot(Route([[0.0, 0.0], [1000.0, 0.0]]), LosParams(500.0, 0.0, R_TURN))
    with pytest.raises(TrackError, match="expected a finite north, found nan"):
        pilot.update(0.0, float("nan"), 0.0, 0.0, U, 1.0)
    with pytest.raises(TrackError, match="sog >= 0"):
        pilot.update(0.0, 0.0, 0.0, 0.0, -1.0, 1.0)


def test_settings_load_from_yaml_units():
    params = load(LosParams, {"lookahead_m": 800, "integral_gain_m_s": 1.5, "turn_rate_deg_min": 20, "wheel_over_lag_s": 15}, "track")
    assert params == LosParams(800.0, 1.5, R_TURN, 15.0)
    assert load(TrackLimits, {"course_difference_limit_deg": 15}, "track").course_difference == pytest.approx(15 * DEG)
    assert load(Current, {"speed_kn": 2, "direction_deg": 90}, "current") == Current(2 * KNOT, 90 * DEG)
    with pytest.raises(ConfigError, match="lookahead_m"):
        load(LosParams, {"lookahead_m": -1, "integral_gain_m_s": 0, "turn_rate_deg_min": 20}, "track")


def test_the_integral_restarts_on_each_leg():
    """The integral holds the current's component across the leg it was built on: after a 90 deg turn that
    component is another one, so the new leg starts from 0 (and builds its own)."""
    route = Route([[0.0, 0.0], [10_000.0, 0.0], [10_000.0, 10_000.0]])
    current = Current(1 * KNOT, 90 * DEG)  # across the first leg, along the second
    _, ds, _ = sail(route, LosParams(500.0, U / 4, R_TURN, 20.0), current, t_end=2400.0)
    k = next(k for k, d in enumerate(ds) if d.switched)
    assert ds[k - 1].e_int * U / 4 == pytest.approx(500.0 * current.speed / math.sqrt(U**2 - current.speed**2), rel=0.05)
    assert ds[k].e_int == 0.0 and ds[k].leg == 1
    # it waits out the turn (the course set to the new leg's) and the approach, then builds again near the line
    resumed = next(j for j in range(k, len(ds)) if ds[j].e_int != 0.0)
    assert resumed > k + 1 and abs(ds[resumed].cross_track) < INTEGRAL_BAND * 500.0
