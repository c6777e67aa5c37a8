"""Track mode from the plant's position to the autopilot's course (issue 16), ROS-free and message-level.

Position kinematics against closed forms, the odometry and route messages, the scenario's route,
and the autopilot core's track mode: guidance in, leg courses announced, any order leaving the track,
other orders and an empty route leaving it, routes it cannot sail refused.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ship_autopilot.core import AutopilotCore, Nav
from ship_autopilot.pd import PDGains
from ship_autopilot.supervision import AutopilotConfig
from ship_autopilot.track import INTEGRAL_BAND, LosParams, TrackLimits, TrackPilot, planned_path
from ship_base.alarms import AlarmName
from ship_base.config import ConfigError, load
from ship_base.units import DEG, DEG_PER_MIN, NS
from ship_sim.position import Current, position_rate, step_position
from ship_sim.route import Route
from ship_sim.scenario import load_scenario, scenario_data
from ship_sim.scenario import Scenario
from ship_msgs import navigation, routes

U = 7.0
LOS = LosParams(lookahead=400.0, integral_gain=1.75, turn_rate=20 * DEG_PER_MIN, wheel_over_lag=30.0)


# ---- position ------------------------------------------------------------------------------
def test_a_straight_run_in_a_current_is_exact():
    current = Current(speed=0.5, direction=math.pi / 2)
    ne = np.zeros(2)
    psi = math.radians(30.0)
    for _ in range(1000):
        ne = step_position(ne, (psi, 0.2), (psi, 0.2), U, 0.1, current)
    n_dot, e_dot = position_rate(psi, U, 0.2, current)
    assert ne == pytest.approx([100.0 * n_dot, 100.0 * e_dot], abs=1e-9)
    assert e_dot == pytest.approx(U * math.sin(psi) + 0.2 * math.cos(psi) + 0.5)


def test_a_steady_turn_lands_on_its_circle_to_second_order():
    """Heading psi = r t at speed U: the circle of radius U/r; the trapezoidal rule's error falls as h^2."""
    r, t_end = 20 * DEG_PER_MIN, 300.0
    errors = []
    for h in (0.2, 0.1):
        ne = np.zeros(2)
        for k in range(round(t_end / h)):
            ne = step_position(ne, (r * k * h, 0.0), (r * (k + 1) * h, 0.0), U, h)
        exact = (U / r) * np.array([math.sin(r * t_end), 1.0 - math.cos(r * t_end)])
        errors.append(np.hypot(*(ne - exact)))
    assert errors[1] < 1e-4  # micrometres to a tenth of a millimetre after 2.1 km of turn
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)


# ---- messages ------------------------------------------------------------------------------
def test_odometry_bytes_are_the_message_rclpy_reads():
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message
    from scipy.spatial.transform import Rotation

    psi, phi = math.radians(200.0), math.radians(-4.0)
    m = deserialize_message(navigation.odometry_bytes(12_300_000_000, "g/odom_ned", "g/base_link_frd", 10.0, -20.0, psi, phi,
                                             11.8, -0.3, 0.02, 0.004), Odometry)
    assert (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id, m.child_frame_id) == (12, 300_000_000, "g/odom_ned", "g/base_link_frd")
    assert (m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z) == (10.0, -20.0, 0.0)
    q = m.pose.pose.orientation
    assert [q.x, q.y, q.z, q.w] == pytest.approx(Rotation.from_euler("ZYX", [psi, 0.0, phi]).as_quat())
    assert (m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.angular.x, m.twist.twist.angular.z) == (11.8, -0.3, 0.02, 0.004)
    assert list(m.pose.covariance) == [0.0] * 36


def test_a_route_message_is_read_in_its_frame_only():
    from ship_msgs import convert as C

    frames = ("odom_ned", "g1/odom_ned")
    assert routes.read_route(routes.route_message([(0, 0), (100, 50)]), frames) == [(0.0, 0.0), (100.0, 50.0)]
    assert routes.read_route(routes.route_message([]), frames) == []
    with pytest.raises(C.InvalidMessage, match="frame_id must be one of 'odom_ned', 'g1/odom_ned'.*found 'map'"):
        routes.read_route(routes.route_message([(0, 0), (1, 1)], frame="map"), frames)
    with pytest.raises(C.InvalidMessage, match="waypoint 1 must be finite"):
        routes.read_route(routes.route_message([(0, 0), (math.nan, 1)]), frames)
    with pytest.raises(C.InvalidMessage, match="at most 1000 waypoints, found 1001"):
        routes.read_route(routes.route_message([(k, 0) for k in range(1001)]), frames)


# ---- scenario ------------------------------------------------------------------------------
def test_track_scenarios_load_and_a_bad_route_is_refused_at_load():
    s = load_scenario("track_cruise_ss5")
    assert s.track_route().n_legs == 6 and s.current.speed == pytest.approx(0.514444, rel=1e-5)
    turns = [math.degrees(s.track_route().turn(k)) for k in range(5)]
    assert turns == pytest.approx([45, -75, 90, -90, 60])
    data, _ = scenario_data("track_ore_calm")
    with pytest.raises(ConfigError, match="route or a setpoint schedule; found both"):
        load(Scenario, dict(data, setpoints=[{"time_s": 0.0, "course_deg": 10.0}]), "s:")
    with pytest.raises(ConfigError, match="doubles back"):
        load(Scenario, dict(data, route=[{"north_m": 0, "east_m": 0}, {"north_m": 100, "east_m": 0}, {"north_m": 0, "east_m": 0}]), "s:")
    with pytest.raises(ConfigError, match="route\\[1\\].north_m: expected a north position in m"):
        load(Scenario, dict(data, route=[{"north_m": 0, "east_m": 0}, {"north_m": "far", "east_m": 0}]), "s:")


def test_the_planned_path_cuts_each_corner_by_the_circle():
    route = Route([(0, 0), (3000, 0), (3000, 3000)])
    radius = U / LOS.turn_rate
    path = planned_path(route, U, LOS.turn_rate, spacing=2.0)
    corner = np.hypot(path[:, 0] - 3000, path[:, 1]).min()
    assert corner == pytest.approx(radius * (1 / math.cos(math.pi / 4) - 1), rel=1e-4)
    assert np.hypot(*np.diff(path, axis=0).T).max() <= 2.0 + 1e-9
    assert tuple(path[0]) == (0.0, 0.0) and tuple(path[-1]) == pytest.approx((3000.0, 3000.0))


# ---- the pilot in a turn -------------------------------------------------------------------
def test_in_a_turn_the_setpoint_is_the_new_legs_course_and_the_integral_waits():
    pilot = TrackPilot(Route([(0, 0), (3000, 0), (3000, 3000)]), LOS, TrackLimits(cross_track=150.0))
    d = pilot.update(0.0, 1000.0, 30.0, 0.0, U, 0.1)  # on leg 0, 30 m to starboard: within the integral band
    assert d.leg == 0 and not pilot.turning and pilot.e_int > 0.0
    d = pilot.update(0.1, 1700.0, 30.0, 0.0, U, 0.1)  # past the wheel-over point (1.2 km + 210 m before the corner)
    assert d.switched and pilot.turning and pilot.e_int == 0.0
    assert d.course_setpoint == pytest.approx(math.pi / 2)  # the new leg's course, not LOS's approach to its line
    pilot.update(0.2, 1800.0, 100.0, 0.5, U, 0.1)  # turning: 1.2 km off the new line, 61 deg short of its course
    assert pilot.turning and pilot.e_int == 0.0
    d = pilot.update(300.0, 2960.0, 1500.0, math.pi / 2, U, 0.1)  # on the new (eastward) leg, 40 m to starboard
    assert not pilot.turning and d.course_setpoint < math.pi / 2  # LOS again: steer back to port
    inside = pilot.e_int
    assert inside > 0.0  # within the band: integrating
    pilot.update(300.1, 3000.0 - 2 * INTEGRAL_BAND * LOS.lookahead, 1500.0, math.pi / 2, U, 0.1)  # 200 m off: beyond it
    assert pilot.e_int == inside


# ---- the autopilot core in track mode ------------------------------------------------------
def _core(track: LosParams | None = LOS) -> AutopilotCore:
    return AutopilotCore(PDGains(kp=2.0, kd=30.0), 35 * DEG, AutopilotConfig(track=track), 0.1, speed=U)


def _nav(north: float, east: float, course: float = 0.0) -> Nav:
    return Nav(north, east, U * math.cos(course), U * math.sin(course))


def test_a_route_puts_the_core_on_track_and_announces_each_legs_course():
    core = _core()
    core.set_route([(0.0, 0.0), (3000.0, 0.0), (3000.0, 3000.0)])
    reply = core.state(0, 0.0, 0.0, _nav(0.0, 50.0))
    assert reply.announce == pytest.approx(0.0) and reply.cross_track == pytest.approx(50.0)
    assert core.setpoint == pytest.approx(-math.atan(50.0 / 400.0) % (2 * math.pi))  # 50 m to starboard: steer to port
    reply = core.state(NS // 10, 0.0, 0.0, _nav(2900.0, 0.0))
    assert reply.announce == pytest.approx(math.pi / 2) and core.setpoint == pytest.approx(math.pi / 2)
    assert core.state(2 * NS // 10, 0.0, 0.0, _nav(2901.0, 0.0)).announce is None


def test_any_order_leaves_the_track_the_legs_own_course_too():
    """An order equal to the leg's course is an order like any other: heading mode on it."""
    for course in (0.0, math.radians(20.0)):
        core = _core()
        core.set_route([(0.0, 0.0), (3000.0, 0.0)])
        assert core.state(0, 0.0, 0.0, _nav(0.0, 0.0)).announce == pytest.approx(0.0)  # the leg's course, announced
        reply = core.set_course(course, NS // 10)
        assert core.track is None and reply.announce == pytest.approx(course) and reply.announce_ns == NS // 10
        assert core.state(2 * NS // 10, 0.0, 0.0, _nav(2.0, 0.0)).cross_track is None


def test_an_empty_route_leaves_track_mode_on_the_course_in_force():
    core = _core()
    core.set_route([(0.0, 0.0), (3000.0, 0.0)])
    core.state(0, 0.0, 0.0, _nav(100.0, 80.0))
    held = core.setpoint
    reply = core.set_route([])
    assert core.track is None and reply.announce == pytest.approx(held) and core.setpoint == pytest.approx(held)
    assert core.set_route([]).announce is None  # already in heading mode: nothing changes


@pytest.mark.parametrize("track, waypoints, reason", [
    (None, [(0, 0), (100, 0)], "no track block"),
    (LOS, [(0, 0), (0, 0)], "must differ"),
    (LOS, [(0, 0), (500, 0), (500, 500)], "needs 1413 m before it"),
])
def test_a_route_the_autopilot_cannot_sail_is_refused_and_alarmed(track, waypoints, reason):
    core = _core(track)
    core.set_route(waypoints)
    assert core.track is None and core.rejected == 1
    assert reason in core.panel.active[AlarmName.REJECTED_INPUT].message


def test_a_state_without_position_holds_the_course():
    core = _core()
    core.set_route([(0.0, 0.0), (3000.0, 0.0)])
    core.state(0, 0.0, 0.0, _nav(0.0, 50.0))
    held = core.setpoint
    assert core.state(NS // 10, 0.0, 0.0, None).cross_track is None and core.setpoint == held


# ---- the closed loop, ROS-free -------------------------------------------------------------
def test_plain_los_holds_the_closed_form_offset_in_a_cross_current_and_ilos_removes_it():
    """The ore carrier on its first leg (north) in a 1 kn current setting east: plain LOS settles where its
    course over ground is the leg's, e = Delta V_c / sqrt(U^2 - V_c^2) = 29.5 m; ILOS drives e to the line."""
    from dataclasses import replace

    from ship_base.config import load_file, resolve
    from ship_bridge.reproduce.track import los_steady_error, simulate

    scenario = load_scenario("track_ore_calm")
    settings = load_file(AutopilotConfig, resolve(scenario.autopilot, "autopilot"))
    t_end = 700.0  # the first leg is 6 km: wheel-over near 770 s
    plain = simulate(scenario, replace(settings, track=replace(settings.track, integral_gain=0.0)), t_end)
    ilos = simulate(scenario, settings, t_end)
    assert plain.leg.max() == 0 and ilos.leg.max() == 0
    expected = los_steady_error(settings.track.lookahead, 7.0, scenario.current.speed)
    assert expected == pytest.approx(29.5, abs=0.05)
    assert plain.cross_track[-1] == pytest.approx(expected, abs=0.3)
    assert np.ptp(plain.cross_track[-1000:]) < 0.3  # settled
    assert abs(ilos.cross_track[-1]) < 1.5 and abs(ilos.cross_track[-1]) < 0.1 * expected
