"""The run summary (``ship_bridge.summary``) of synthetic logs: a 159 deg turn and a two-leg route, against closed forms.

The logs are written as the recorder writes them (:class:`ship_bridge.bag.BagWriter`, the project's CDR
encoders): the ore carrier's states of one graph, the autopilot's announced courses and, for a live route, the
``/bridge/route`` message. The heading of the turn is a second-order step response (test_step_metrics.py); the
route's positions are offsets from the legs chosen so that each leg's figures are known by construction.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ship_base.config import load
from ship_bridge.bag import BagWriter
from ship_bridge.run_report import print_summary
from ship_bridge.summary import log_metrics
from ship_msgs import cdr
from ship_msgs import topics as T
from ship_sim.scenario import Scenario, scenario_data
from ship_sim.vessel import vessel_info

GRAPH = "gtest"
FRAME = T.graph_frame(GRAPH)
INFO = vessel_info("ore_carrier")
U, DT = INFO.speed, INFO.sample_period
ZETA, WN = 0.5, 0.05
WD = WN * math.sqrt(1 - ZETA**2)
MP = math.exp(-ZETA * math.pi / math.sqrt(1 - ZETA**2))


def y(t):
    return 1 - np.exp(-ZETA * WN * t) * (np.cos(WD * t) + ZETA / math.sqrt(1 - ZETA**2) * np.sin(WD * t))


def ydot(t):
    return WN / math.sqrt(1 - ZETA**2) * np.exp(-ZETA * WN * t) * np.sin(WD * t)


def write_log(directory, heading, rate, north, east, north_dot, east_dot, courses=(), routes=(), orders=()):
    """States k = 0.. at k DT, announced courses ``(t s, deg)``, the console's orders ``(t s, deg)`` and routes
    ``(t s, waypoints)`` -> the log directory."""
    from rclpy.serialization import serialize_message

    from ship_msgs.routes import route_message

    w = BagWriter(directory, T.LOG_CHANNELS)
    announce = lambda t, c: cdr.encode_joint_state(round(t / DT) * 100_000_000, FRAME, ("course",), (math.radians(c) % (2 * math.pi),))  # noqa: E731
    events = sorted([(round(t / DT), 0, announce(t, c), T.SET_COURSE.name) for t, c in courses]
                    + [(round(t / DT), 0, announce(t, c), T.COURSE_ORDER.name) for t, c in orders]
                    + [(round(t / DT), 0, serialize_message(route_message(wps)), T.ROUTE.name) for t, wps in routes])
    for k in range(len(heading)):
        ns = k * 100_000_000
        while events and events[0][0] == k:  # an order is logged before the state it applies to, as in lockstep
            _, _, data, topic = events.pop(0)
            w.write(topic, data, ns)
        w.write(T.STATE.name, cdr.encode_joint_state(ns, FRAME, INFO.state_names, (heading[k] % (2 * math.pi), 0.0, north[k], east[k]),
                                                     (rate[k], 0.0, north_dot[k], east_dot[k])), ns)
    # a forged state, as the recorder keeps it: apart, on the evidence channel (the summary reads the graph's own only)
    w.write(T.REFUSED_PREFIX + T.STATE.name, cdr.encode_joint_state(0, FRAME, INFO.state_names, (3.0, 0.0, 0.0, 0.0), (0.0,) * 4), 0)
    return w.close()


def scenario(name: str, **changes) -> Scenario:
    data, where = scenario_data(name)
    data.update(changes)
    for key in [k for k, v in changes.items() if v is None]:
        data.pop(key)
    return load(Scenario, data, where)


def turn_log(tmp_path, t_order: float):
    """0 -> 201 deg (159 deg to port) ordered at ``t_order``, then 1000 s of the closed-form response."""
    t = np.arange(round((t_order + 1000.0) / DT) + 1) * DT
    tau = np.clip(t - t_order, 0.0, None)
    turn = -math.radians(159.0)
    heading, rate = turn * y(tau), turn * ydot(tau)
    north, east = np.cumsum(U * np.cos(heading)) * DT, np.cumsum(U * np.sin(heading)) * DT
    log = write_log(tmp_path / "run", heading, rate, north, east, U * np.cos(heading), U * np.sin(heading),
                    courses=[(0.0, 0.0), (t_order, 201.0)])
    return log, t


@pytest.mark.parametrize("lockstep", [True, False])
def test_a_159_deg_turn_to_port(tmp_path, capsys, lockstep):
    t_order = 50.0
    log, t = turn_log(tmp_path, t_order)
    sc = scenario("course_change_30", setpoints=[{"time_s": t_order, "course_deg": 201.0}])
    m = log_metrics(log, sc, INFO, FRAME, lockstep=lockstep)
    assert m["states_logged"] == t.size and m["routes"] == []  # the other graph's state is not counted
    changes = [c for c in m["course_changes"] if "overshoot_deg" in c]
    assert len(changes) == 1
    c = changes[0]
    assert c["t0_s"] == pytest.approx(t_order) and c["change_deg"] == pytest.approx(-159.0) and c["turn_deg"] == pytest.approx(-159.0)
    assert c["overshoot_deg"] == pytest.approx(159.0 * MP, rel=1e-5)  # the peak (72.55 s) falls between samples
    t10 = _level_time(0.1)
    assert c["rise_time_s"] == pytest.approx(_level_time(0.9) - t10, abs=1e-2)
    assert abs(c["steady_state_error_deg"]) < 1e-6
    window = t[t >= t_order].size * DT  # the mean over the samples of the 1000 s after the order
    a = INFO.energy_loss
    j = (0.5 * math.radians(159.0) ** 2 * (1 + 4 * ZETA**2) / (4 * ZETA * WN)
         + a.a_rr / a.a_vv * (INFO.time_scale * math.radians(159.0)) ** 2 * WN / (4 * ZETA)) / window
    assert c["energy_loss_J"] == pytest.approx(j, rel=2e-3)
    print_summary({"scenario": sc.name, "vessel": sc.vessel, "seed": sc.seed, "log": str(log), **m})
    out = capsys.readouterr().out
    assert f"course 0.0 -> 201.0 deg at t=50 s: overshoot {159.0 * MP:.2f} deg, rise (10-90 %) {c['rise_time_s']:.1f} s" in out


def _level_time(level: float) -> float:
    from scipy.optimize import brentq

    return brentq(lambda s: y(s) - level, 0.0, math.pi / WD)


# the route: 6 km north, then 6 km east (a 90 deg turn to starboard); leg 2 is the last
ROUTE = [(0.0, 0.0), (6000.0, 0.0), (6000.0, 6000.0)]
M, N = 3000, 4000  # states of each half of the legs' active times


def route_states(pre: int = 0):
    """Positions off the legs by construction: leg 1 (north) 30 m to starboard, then 10 m; leg 2 (east) 50 m to
    starboard, then 5 m to port; then past the last waypoint (finished). ``pre`` states before the route, 30 m
    to starboard of leg 1's line, at 0.7 m a state up to its first waypoint."""
    step = U * DT
    north = [-step * np.arange(pre, 0, -1), step * np.arange(2 * M)]
    east = [np.full(pre, 30.0), np.r_[np.full(M, 30.0), np.full(M, 10.0)]]
    # the first state after leg 1 is 50 m from the waypoint: within the wheel-over distance, so the pilot turns
    north += [np.full(N, 6000.0 - 50.0), np.full(N, 6000.0 + 5.0), np.full(50, 6000.0 - 100.0)]
    east += [step * np.arange(N), step * np.arange(N, 2 * N), 6000.0 + step * np.arange(1, 51)]
    north, east = np.concatenate(north), np.concatenate(east)
    on_leg_2 = np.arange(north.size) >= pre + 2 * M
    heading = np.where(on_leg_2, math.pi / 2, 0.0)
    return heading, north, east, U * np.cos(heading), U * np.sin(heading), pre + 2 * M


def check_route(r, start_s: float):
    assert r["legs_reached"] == 2 and r["n_legs"] == 2 and r["waypoints"] == 3 and r["states_missing"] == 0
    leg1, leg2 = r["legs"]
    assert leg1["course_deg"] == pytest.approx(0.0) and leg2["course_deg"] == pytest.approx(90.0)
    assert leg1["from_s"] == pytest.approx(start_s) and leg2["from_s"] == pytest.approx(start_s + 2 * M * DT)
    assert leg1["rms_m"] == pytest.approx(math.sqrt((30.0**2 + 10.0**2) / 2)) and leg1["max_abs_m"] == pytest.approx(30.0)
    assert leg1["steady_rms_m"] == pytest.approx(10.0) and leg1["steady_max_abs_m"] == pytest.approx(10.0)
    assert leg2["rms_m"] == pytest.approx(math.sqrt((50.0**2 + 5.0**2) / 2)) and leg2["max_abs_m"] == pytest.approx(50.0)
    assert leg2["steady_rms_m"] == pytest.approx(5.0) and leg2["steady_max_abs_m"] == pytest.approx(5.0)
    assert leg1["turn_excursion_m"] is None and leg2["turn_excursion_m"] > 0.0
    assert r["end_of_track_s"] == pytest.approx(start_s + (2 * M + 2 * N) * DT)  # past the last waypoint: finished


def test_a_two_leg_route_of_the_scenario(tmp_path, capsys):
    heading, north, east, vn, ve, switch = route_states()
    log = write_log(tmp_path / "run", heading, np.zeros_like(heading), north, east, vn, ve, courses=[(0.0, 0.0), (switch * DT, 90.0)])
    sc = scenario("track_ore_calm", route=[{"north_m": n, "east_m": e} for n, e in ROUTE])
    m = log_metrics(log, sc, INFO, FRAME, lockstep=True)
    assert m["course_changes"] == []
    (r,) = m["routes"]
    assert r["source"] == "scenario" and r["from_s"] == 0.0 and r["to_s"] is None
    check_route(r, 0.0)
    # the turn's excursion: the largest distance from the planned path (the legs joined by a 1.2 km circle) in the
    # first half of leg 2, where the ship is 50 m to starboard of the line
    from ship_autopilot.supervision import AutopilotConfig
    from ship_autopilot.track import planned_path
    from ship_base.config import load_file, resolve
    from ship_sim.route import Route

    settings = load_file(AutopilotConfig, resolve("ore_track", "autopilot"))
    path = planned_path(Route(ROUTE), U, settings.track.turn_rate)
    first_half = slice(switch, switch + N)
    d = np.hypot(north[first_half, None] - path[None, :, 0], east[first_half, None] - path[None, :, 1]).min(axis=1)
    assert r["legs"][1]["turn_excursion_m"] == pytest.approx(d.max())
    print_summary({"scenario": sc.name, "vessel": sc.vessel, "seed": sc.seed, "log": str(log), **m})
    out = capsys.readouterr().out
    assert "route (scenario, 3 waypoints) t=0 s: 2 of 2 legs reached, end of track at t=1400 s" in out
    assert "leg 1 on 000.0 deg, t=0-600 s: cross-track RMS 22.4 m, max 30.0 m (whole leg); second half RMS 10.0 m, max 10.0 m\n" in out
    assert "leg 2 on 090.0 deg, t=600-1400 s: cross-track RMS 35.5 m, max 50.0 m (from the wheel-over); second half RMS 5.0 m, max 5.0 m; turn" in out
    assert "e_ss" not in out


def test_a_route_sent_live_then_left_for_a_course(tmp_path):
    """Heading mode on 350 deg, a route on /bridge/route at t = 100 s, a course of 045 ordered after the end of track:
    the leg courses the autopilot announced are the route's, not course changes; the order leaves the route."""
    pre = 1000
    heading, north, east, vn, ve, switch = route_states(pre)
    t_left = (heading.size - 10) * DT
    courses = [(0.0, 350.0), (pre * DT, 0.0), (switch * DT, 90.0), (t_left, 45.0)]
    bad = [(5.0, 5.0), (5.0, 5.0)]  # two waypoints alike: refused by the autopilot, the mode stays
    log = write_log(tmp_path / "run", heading, np.zeros_like(heading), north, east, vn, ve, courses=courses,
                    routes=[(50.0, bad), (pre * DT, ROUTE)], orders=[(0.0, 350.0), (t_left, 45.0)])
    sc = scenario("track_ore_calm", route=None)
    m = log_metrics(log, sc, INFO, FRAME, lockstep=False)
    (r,) = m["routes"]
    assert r["source"] == T.ROUTE.name and r["from_s"] == pytest.approx(100.0) and r["to_s"] == pytest.approx(t_left)
    check_route(r, 100.0)
    assert [(round(c["from_deg"], 6), round(c["to_deg"], 6)) for c in m["course_changes"]] == [(0.0, 350.0), (90.0, 45.0)]
    assert m["course_changes"][1]["t0_s"] == pytest.approx(t_left)
