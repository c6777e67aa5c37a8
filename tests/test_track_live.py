"""Track control on a live bridge driven from outside (issue 16): a route sent with one ``ros2 topic pub``, then drift.

``bringup.py --live --vessel ore_carrier`` at 25x real time, calm. An outside process publishes a
three-waypoint route once the way ``ros2 topic pub --once -w 2 --keep-alive 1 /bridge/route
nav_msgs/msg/Path ...`` does (``tests/hostile_peer.py route``); the ship follows it through the
turn; then the drift: ``ros2 param set /plant current.speed_kn 8`` (a current across the second
leg stronger than plain LOS can hold within the cross-track limit; the integral does not act that
far off the track), and back to 0. Every assertion reads the MCAP log.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from live_session import Bridge, client_context
from ship_autopilot.track import Route, cross_track
from ship_bridge.bag import read_messages, read_raw
from ship_bridge.run import LiveGraph
from ship_msgs import convert as C
from ship_msgs import topics as T

pytestmark = pytest.mark.graph

PEER = [sys.executable, str(Path(__file__).with_name("hostile_peer.py"))]
RTF = 25.0  # at 50x a host loaded by a parallel test held commands back past the plant's 10 s age limit
WAYPOINTS = [(0.0, 0.0), (1000.0, 0.0), (31000.0, 15000.0)]  # north, east [m]: a 26.6 deg turn onto a 33.5 km leg
DRIFT_AT = 320.0  # sim s: the second leg reached (wheel-over near 90 s) and settled
DRIFT_KN = 8.0
LIMIT = 150.0  # m: config/autopilot/default.yaml's track_limits (the default)


@pytest.fixture(scope="module")
def track(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("track")
    graph = LiveGraph(log_dir=tmp / "logs", vessel="ore_carrier", rtf=RTF, extra=["--sensors", "ideal"]).start()  # the true state
    # the route's publisher starts with the graph: like ros2 topic pub -w 2 it waits for its two readers (the autopilot,
    # the recorder), so the route goes in as the graph connects (started once the graph sailed, on a host loaded by two
    # other test workers its start and discovery took 10 s of wall time, 250 s of sim: the ship was past the first leg)
    route = subprocess.Popen([*PEER, "route", T.WORLD_FRAME, *(f"{n},{e}" for n, e in WAYPOINTS)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    out: dict = {}
    with client_context(graph) as context:
        bridge = Bridge(context, RTF)
        _, err = route.communicate(timeout=120)
        assert route.returncode == 0, err[-2000:]
        bridge.sail_to(DRIFT_AT)
        ok, reason = bridge.set(T.PLANT, "current.direction_deg", 90.0)
        assert ok, reason
        for speed, sail in ((DRIFT_KN, 100.0), (0.0, 180.0)):  # off the track within some 40 s; back within 150 s
            ok, reason = bridge.set(T.PLANT, "current.speed_kn", speed)
            assert ok, reason
            out.setdefault("current_set", []).append(bridge.t)
            bridge.sail(sail)
        out["result"] = graph.stop(timeout=60)
    return out


def _log(track) -> Path:
    return track["result"].check().log


def _states(track) -> np.ndarray:
    """``(t, north, east, heading)`` of the graph's states."""
    rows = []
    for _, _, m in read_messages(_log(track), [T.STATE.name]):
        ns, j = C.read_joint_state(m)
        rows.append((ns * 1e-9, j["north"][0], j["east"][0], j["yaw"][0]))
    return np.array(rows)


def _track_alarms(track, name: str) -> list[tuple[float, int]]:
    """``[(stamp s, level)]`` of the autopilot's ``name`` alarm on /diagnostics."""
    out = []
    for _, _, m in read_messages(_log(track), [T.DIAGNOSTICS.name]):
        for status_name, level, _ in C.read_diagnostics(m):
            if status_name == f"autopilot/{name}":
                out.append((C.stamp_ns(m.header.stamp) * 1e-9, level))
    return out


LEG2 = math.degrees(math.atan2(15000.0, 30000.0))


def _leg2_at(track) -> float:
    """Sim time [s] of the wheel-over onto the second leg (its course announced)."""
    return next(t * 1e-9 for _, t, m in read_messages(_log(track), [T.SET_COURSE.name]) if math.degrees(m.position[0]) == pytest.approx(LEG2))


def test_the_route_sent_once_is_taken_and_its_legs_announced(track):
    (route_at,) = [m.log_time * 1e-9 for m in read_raw(_log(track), [T.ROUTE.name])]
    # before the first leg's wheel-over (near 90 s if the route came at 0; measured: 0 to 54 s on a host loaded by two
    # other test workers), or the tests below see a ship that sailed past the first leg
    assert route_at < 80.0, f"the route went in only at t = {route_at:.0f} s, once the ship had sailed on"
    courses = [math.degrees(m.position[0]) for _, _, m in read_messages(_log(track), [T.SET_COURSE.name])]
    assert courses[-2:] == [pytest.approx(0.0), pytest.approx(LEG2)]  # the first leg's course, then the second's at wheel-over
    summary = track["result"].check().summary
    assert summary["nodes"][T.AUTOPILOT]["rejected"] == 0


def test_the_ship_follows_the_route_through_the_turn(track):
    s = _states(track)
    route = Route(WAYPOINTS)
    before = s[s[:, 0] < track["current_set"][0]]
    # settled on the second leg's line from 200 s after the wheel-over until the drift (measured: the default autopilot
    # steps its setpoint and turns faster than the 30 deg/min planned; 45 m beyond the line at most, 4 m after 200 s)
    on_leg2 = before[before[:, 0] > _leg2_at(track) + 200.0]
    _, e = cross_track(route.leg(1), on_leg2[:, 1], on_leg2[:, 2])
    assert on_leg2.size and np.abs(e).max() < 20.0, np.abs(e).max()
    # the whole way, never far from the legs (the planned turn itself passes R (1/cos 13.3 deg - 1) = 22 m off the corner)
    dist = np.minimum(np.abs(cross_track(route.leg(0), before[:, 1], before[:, 2])[1]),
                      np.abs(cross_track(route.leg(1), before[:, 1], before[:, 2])[1]))
    assert dist.max() < 60.0, dist.max()
    assert _track_alarms(track, "cross_track") == [] or min(t for t, _ in _track_alarms(track, "cross_track")) > track["current_set"][0]


def test_the_drift_raises_the_cross_track_alarm_as_the_limit_is_crossed_and_it_clears(track):
    s = _states(track)
    s = s[s[:, 0] > _leg2_at(track) + 200.0]
    _, e = cross_track(Route(WAYPOINTS).leg(1), s[:, 1], s[:, 2])
    beyond = s[np.abs(e) > LIMIT, 0]
    assert beyond.size, f"the drift never took the ship {LIMIT} m off the track (max {np.abs(e).max():.0f} m)"
    alarms = _track_alarms(track, "cross_track")
    raised = [t for t, level in alarms if level == 1]
    assert raised, alarms
    # raised on the very state that first lay beyond the limit (the autopilot's answer to it), not later
    assert raised[0] == pytest.approx(beyond[0], abs=0.05), (raised[0], beyond[0])
    assert track["current_set"][0] < raised[0] < track["current_set"][1]
    cleared = [t for t, level in alarms if level == 0 and t > raised[0]]
    assert cleared and cleared[0] < track["current_set"][1] + 180.0  # back on track once the current is gone
    assert np.abs(e[s[:, 0] > cleared[0]]).max() < LIMIT


def test_odometry_and_the_human_edge_agree_with_the_state(track):
    odom = [m for _, _, m in read_messages(_log(track), [T.ODOMETRY.name])]
    assert odom and odom[-1].header.frame_id.endswith("/" + T.WORLD_FRAME) and odom[-1].child_frame_id.endswith("/" + T.BODY_FRAME)
    s = _states(track)
    last = odom[-1]
    t_last = C.stamp_ns(last.header.stamp) * 1e-9
    row = s[np.argmin(np.abs(s[:, 0] - t_last))]
    assert (last.pose.pose.position.x, last.pose.pose.position.y) == pytest.approx((row[1], row[2]))
    assert 2 * math.atan2(last.pose.pose.orientation.z, last.pose.pose.orientation.w) % (2 * math.pi) == pytest.approx(row[3] % (2 * math.pi))
    sog = [m.data for _, _, m in read_messages(_log(track), [T.SOG_KN.name])]
    assert sog and sog[0] == pytest.approx(7.0 / 0.514444, rel=1e-3)  # calm, no current yet: the ship's own speed
    xte = [m.data for _, _, m in read_messages(_log(track), [T.XTE_M.name])]
    assert xte and max(abs(x) for x in xte) > LIMIT


def test_the_summary_scores_the_route_per_leg_and_not_its_leg_courses_as_course_changes(track):
    summary = track["result"].check().summary
    (r,) = summary["routes"]
    assert r["source"] == T.ROUTE.name and r["legs_reached"] == 2 and r["to_s"] is None and r["states_missing"] == 0
    leg1, leg2 = r["legs"]
    assert leg1["course_deg"] == pytest.approx(0.0) and leg2["course_deg"] == pytest.approx(LEG2)
    # the wheel-over's state; its announcement is logged at the recorder's sim time, a few states later in a live run
    assert _leg2_at(track) - 0.5 < leg2["from_s"] <= _leg2_at(track)
    assert leg2["max_abs_m"] > LIMIT  # the drift took the ship off the second leg
    # leg 1 has figures unless the route came in once the ship had sailed past its wheel-over (a loaded host)
    assert "rms_m" not in leg1 or leg1["max_abs_m"] < 60.0
    assert all(abs(c["change_deg"]) < 1e-6 for c in summary["course_changes"])  # only the course it engaged on


def test_the_summary_replays_the_autopilots_own_cross_track_error(track):
    """Every cross-track error the autopilot published (once a sim second) is, to the last bit, the replay's at a whole second."""
    from ship_autopilot.supervision import AutopilotConfig
    from ship_base.config import load_file, resolve
    from ship_bridge.summary import follow, read_states
    from ship_sim.vessel import vessel_info

    info = vessel_info("ore_carrier")
    r = track["result"].check().summary["routes"][0]
    states = read_states(_log(track), info.state_names, info.steering_joint).between(r["from_s"], math.inf)
    run = follow(states, Route(WAYPOINTS), load_file(AutopilotConfig, resolve("default", "autopilot")), info.sample_period)
    whole = run.cross_track[np.round(run.t * 1e9).astype(np.int64) % 1_000_000_000 == 0]
    published = np.array([m.data for _, _, m in read_messages(_log(track), [T.XTE_M.name])])
    assert published.size > 300 and np.isin(published, whole).all()
