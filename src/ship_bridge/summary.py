"""The run's figures, from its MCAP log: what bringup prints and writes (``summary.json``) at the end of a run, with
the nodes' account of it (:mod:`ship_bridge.run_report`).

What the log says about the run (:func:`log_metrics`):

- **heading mode**: the step metrics and J of each course change
  (:func:`ship_autopilot.metrics.step_metrics`): the scenario's setpoints in lockstep, the courses
  the autopilot announced (:func:`courses_taken`) in a live run;
- **track mode** (a scenario's ``route:``, or a route sent on ``/bridge/route`` while the graph
  ran): per leg of each route followed, the cross-track error on the leg (RMS and largest) and on
  its steady part, the second half of the leg's active time (the turn into the leg and its
  settling are in the first half on legs of several km), and the turn's excursion from the
  planned path (the legs joined by circles of radius U / r_turn). The cross-track error is the
  track pilot's own: the logged positions are fed to the same
  :class:`~ship_autopilot.track.TrackPilot` the autopilot ran (:func:`follow`), which gives back
  the active leg and the cross-track error of every state as the node had them, on a complete log
  and the autopilot's settings file (a parameter changed at run time is not replayed). The leg
  courses the autopilot announces in track mode are not course changes of heading mode;
- **roll** where the vessel models it.

``scripts/reproduce.py track`` computes its figures with the same functions (:func:`read_states`,
:func:`follow`, :func:`leg_metrics`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from ship_base.units import NS, wrap_to_pi
from ship_msgs import topics as T


def courses_taken(log: Path) -> list[tuple[float, float]]:
    """``[(log time s, course rad)]``: the first course the autopilot announced and each change of it.

    A live run's course changes are the orders the autopilot took (from ``ros2 topic pub`` or the
    console), in the log at the sim time they were announced. In track mode the autopilot
    announces each leg's course as it turns onto the leg. The one reader of ``/autopilot/set_course``.
    """
    from ship_bridge.bag import read_raw
    from ship_msgs.convert import InvalidMessage, parse_joint_state

    out: list[tuple[float, float]] = []
    for m in read_raw(log, [T.SET_COURSE.name]):  # the graph's own announcements (the recorder keeps others apart)
        try:
            course = parse_joint_state(m.data, ("course",))[2]["course"][0]
        except InvalidMessage:
            continue
        if not out or abs(wrap_to_pi(course - out[-1][1])) > 1e-12:
            out.append((m.log_time * 1e-9, course))
    return out


@dataclass(frozen=True)
class States:
    """A graph's states as logged on ``/ship/state``, one entry per state (SI).

    Attributes
    ----------
    t : ndarray
        Stamp [s of sim time].
    heading, rate : ndarray
        Gyro heading psi [rad, 0..2 pi] and yaw rate [rad/s].
    steering : ndarray
        Steering actuator's angle [rad] (rudder, or pod on the cruise ship).
    roll : ndarray
        Roll angle [rad]; NaN where the vessel has no roll.
    north, east, north_dot, east_dot : ndarray
        Position [m] in odom_ned and velocity over ground [m/s].
    """

    t: np.ndarray
    heading: np.ndarray
    rate: np.ndarray
    steering: np.ndarray
    roll: np.ndarray
    north: np.ndarray
    east: np.ndarray
    north_dot: np.ndarray
    east_dot: np.ndarray

    def __len__(self) -> int:
        return self.t.size

    def between(self, start: float, end: float) -> "States":
        """The states with ``start <= t < end`` [s]."""
        keep = (self.t >= start) & (self.t < end)
        return States(*(getattr(self, f)[keep] for f in self.__dataclass_fields__))


def read_states(log: str | Path, state_names: tuple[str, ...], steering_joint: str) -> States:
    """The graph's states in a log, ``state_names`` its vessel's joints.

    The log's ``/ship/state`` holds the graph's own states only (the recorder keeps what is not on
    ``/refused/ship/state``); states that do not parse or name other joints are skipped.
    """
    from ship_bridge.bag import read_raw
    from ship_msgs.convert import InvalidMessage, parse_joint_state

    rows = []
    for m in read_raw(log, [T.STATE.name]):
        try:
            ns, _, joints = parse_joint_state(m.data)
        except InvalidMessage:
            continue
        if tuple(joints) != state_names:
            continue
        north, east = joints["north"], joints["east"]
        rows.append((ns / NS, *joints["yaw"], joints[steering_joint][0], joints.get("roll", (np.nan,))[0], north[0], east[0], north[1], east[1]))
    columns = np.array(rows, dtype=float).reshape(-1, 9).T
    return States(*columns)


@dataclass(frozen=True)
class TrackRun:
    """A logged track run replayed through track control.

    Attributes
    ----------
    t : ndarray
        Sim time of each state [s].
    north, east : ndarray
        Position [m].
    cog : ndarray
        Course over ground [rad].
    leg : ndarray of int
        Active leg at each state.
    cross_track : ndarray
        e to the active leg [m], + to starboard.
    finished : ndarray of bool
        The last waypoint is passed (the last leg's course held, no guidance).
    """

    t: np.ndarray
    north: np.ndarray
    east: np.ndarray
    cog: np.ndarray
    leg: np.ndarray
    cross_track: np.ndarray
    finished: np.ndarray


def follow(states: States, route, settings, sample_period: float) -> TrackRun:
    """Feed logged states to the track control an autopilot with ``settings`` ran on ``route``, from its first state.

    The pilot is a pure function of the positions it is fed, so this gives back the node's active
    leg and cross-track error of every state (with the node's own arithmetic: scalar course and
    speed over ground, the control period ``sample_period`` [s] as the integral's step).
    ``settings`` is the autopilot's :class:`~ship_autopilot.supervision.AutopilotConfig`.
    """
    from ship_autopilot.track import TrackPilot
    from ship_base.alarms import AlarmPanel

    pilot = TrackPilot(route, settings.track, settings.track_limits, AlarmPanel("replay"))
    n = len(states)
    cog = np.empty(n)
    legs = np.empty(n, dtype=int)
    e = np.empty(n)
    finished = np.empty(n, dtype=bool)
    for k in range(n):
        vn, ve = float(states.north_dot[k]), float(states.east_dot[k])
        cog[k] = math.atan2(ve, vn) % (2 * math.pi)
        d = pilot.update(float(states.t[k]), float(states.north[k]), float(states.east[k]), cog[k], math.hypot(vn, ve), sample_period)
        legs[k], e[k], finished[k] = d.leg, d.cross_track, d.finished
    return TrackRun(states.t, states.north, states.east, cog, legs, e, finished)


def leg_metrics(run: TrackRun, route, path: Optional[np.ndarray] = None) -> list[dict[str, Any]]:
    """Per leg of ``route``: cross-track figures of the replayed ``run`` [m] (see the module docstring).

    Each leg's entry: ``leg`` (1-based), ``course_deg``, ``from_s``/``to_s`` (its active time,
    until the last waypoint is passed), ``rms_m`` and ``max_abs_m`` over that time,
    ``steady_rms_m`` and ``steady_max_abs_m`` over its second half, and ``turn_excursion_m``:
    the largest distance from ``path`` (:func:`~ship_autopilot.track.planned_path`) from the
    wheel-over into the leg to the middle of its active time (None on the first leg, or without a
    path). A leg with fewer than two active states has only ``leg`` and ``course_deg``.
    """
    distance = None
    if path is not None and len(run.t):
        from scipy.spatial import cKDTree

        distance, _ = cKDTree(path).query(np.stack([run.north, run.east], axis=1))
    out = []
    for k, leg in enumerate(route.legs):
        entry: dict[str, Any] = {"leg": k + 1, "course_deg": math.degrees(leg.alpha) % 360.0}
        idx = np.flatnonzero((run.leg == k) & ~run.finished)
        if idx.size >= 2:
            e = run.cross_track[idx]
            steady = e[idx.size // 2:]
            excursion = float(distance[idx[: idx.size // 2]].max()) if distance is not None and k else None
            entry.update(from_s=float(run.t[idx[0]]), to_s=float(run.t[idx[-1]]), rms_m=float(np.sqrt(np.mean(e**2))),
                         max_abs_m=float(np.max(np.abs(e))), steady_rms_m=float(np.sqrt(np.mean(steady**2))),
                         steady_max_abs_m=float(np.max(np.abs(steady))), turn_excursion_m=excursion)
        out.append(entry)
    return out


@dataclass(frozen=True)
class RouteFollowed:
    """A route the autopilot followed: from ``start`` until ``end`` [s of sim time] (inf: the end of the log)."""

    start: float
    end: float
    route: Any  # ship_sim.route.Route
    source: str  # "scenario" or the topic it came on


def _world_frames(frame: str) -> tuple[str, ...]:
    """The route frames the autopilot of the graph whose body frame is ``frame`` accepts."""
    suffix = "/" + T.BODY_FRAME
    graph_id = frame[: -len(suffix)] if frame.endswith(suffix) else ""
    return (T.WORLD_FRAME, T.world_frame(graph_id))


def orders_given(log: Path) -> list[float]:
    """Log times [s] of the console's orders (``/console/course_order``): each one leaves track mode."""
    from ship_bridge.bag import read_raw

    return [m.log_time * 1e-9 for m in read_raw(log, [T.COURSE_ORDER.name])]


def routes_followed(log: Path, scenario, frame: str, settings, speed: float) -> list[RouteFollowed]:
    """The routes the autopilot followed in a run: the scenario's from t = 0, those sent on ``/bridge/route`` and the NMEA
    gateway's legs (``/nmea/route``).

    A route sent is taken as the autopilot takes it (:meth:`~ship_autopilot.core.AutopilotCore.set_route`):
    one it would refuse (another frame, a turn without room for its wheel-over, no track settings)
    leaves the mode as it was; an empty one ends track mode. A route is also left at the console's
    next order (:func:`orders_given`), whatever its course: any order leaves track mode.
    """
    from ship_autopilot.track import check_route
    from ship_bridge.bag import read_messages
    from ship_msgs.convert import InvalidMessage, read_joint_state
    from ship_msgs.routes import read_route, read_route_joints
    from ship_sim.route import Route, TrackError

    taken: list[tuple[float, Optional[Any], str]] = []  # (time, route or None for an empty one, source)
    if scenario.route:
        taken.append((0.0, scenario.track_route(), "scenario"))
    frames = _world_frames(frame)
    for topic, ns, msg in read_messages(log, [T.ROUTE.name, T.NMEA_ROUTE.name]):
        try:
            if topic == T.NMEA_ROUTE.name:  # the gateway's own (the log keeps only those on its channel)
                waypoints = read_route_joints(read_joint_state(msg)[1])
            else:
                waypoints = read_route(msg, frames)
            if not waypoints:
                taken.append((ns * 1e-9, None, topic))
                continue
            if settings.track is None:
                continue
            route = Route(waypoints)
            check_route(route, settings.track, speed)
        except (InvalidMessage, TrackError):
            continue  # refused by the autopilot: the mode and course stay
        taken.append((ns * 1e-9, route, topic))
    orders = orders_given(log)
    out = []
    for i, (start, route, source) in enumerate(taken):
        if route is None:
            continue
        end = taken[i + 1][0] if i + 1 < len(taken) else math.inf
        left = next((t for t in orders if start <= t < end), None)
        out.append(RouteFollowed(start, end if left is None else left, route, source))
    return out


def route_metrics(states: States, followed: RouteFollowed, settings, info) -> dict[str, Any]:
    """The figures of one route followed (:func:`leg_metrics` on :func:`follow`), with when and how completely."""
    from ship_autopilot.track import planned_path

    mine = states.between(followed.start, followed.end)
    route = followed.route
    out: dict[str, Any] = {"from_s": followed.start, "to_s": followed.end if math.isfinite(followed.end) else None,
                           "source": followed.source, "waypoints": int(len(route.waypoints)), "n_legs": route.n_legs}
    if len(mine) < 2:
        return {**out, "legs": [], "legs_reached": 0, "end_of_track_s": None, "states_missing": 0}
    run = follow(mine, route, settings, info.sample_period)
    path = planned_path(route, info.speed, settings.track.turn_rate)
    done = np.flatnonzero(run.finished)
    # the replay is the node's own track control only on a complete log (the integral advances per state)
    missing = int(round((mine.t[-1] - mine.t[0]) / info.sample_period)) + 1 - len(mine)
    return {**out, "legs": leg_metrics(run, route, path), "legs_reached": int(run.leg.max()) + 1,
            "end_of_track_s": float(run.t[done[0]]) if done.size else None, "states_missing": missing}


def log_metrics(log: Path, scenario, info, frame: str, lockstep: bool = True) -> dict:
    """What the log says about the run (module docstring): course changes, routes followed, roll where modelled.

    The course changes are the scenario's setpoints in lockstep, the courses the autopilot took
    (:func:`courses_taken`) in a live run; a course announced while a route was followed is a leg's,
    counted in the route's figures.
    """
    from ship_autopilot.metrics import step_metrics
    from ship_sim.scenario import SetpointEvent

    states = read_states(log, info.state_names, info.steering_joint)
    if len(states) < 2:
        return {"course_changes": [], "routes": [], "roll": None, "states_logged": len(states)}
    t = states.t
    heading = np.unwrap(states.heading)
    courses = courses_taken(log)
    followed: list[RouteFollowed] = []
    routes = []
    if scenario.route or _routes_logged(log):
        from ship_autopilot.supervision import AutopilotConfig
        from ship_base.config import load_file, resolve

        settings = load_file(AutopilotConfig, resolve(scenario.autopilot, "autopilot"))
        followed = routes_followed(log, scenario, frame, settings, info.speed)
        routes = [route_metrics(states, f, settings, info) for f in followed]

    def in_track(time: float) -> bool:
        return any(f.start <= time < f.end for f in followed)

    changes = []
    previous = scenario.initial_heading
    events = list(scenario.setpoints) if lockstep else [SetpointEvent(time=t_s, course=c) for t_s, c in courses]
    for i, ev in enumerate(events):
        end = events[i + 1].time if i + 1 < len(events) else t[-1] + 1.0
        end = min([end, *(f.start for f in followed if ev.time < f.start)])  # a route taken ends heading mode
        if in_track(ev.time):
            previous = ev.course  # a leg's course
            continue
        mask = (t >= ev.time) & (t < end)
        change = float(wrap_to_pi(ev.course - previous))
        entry = {"t0_s": ev.time, "from_deg": math.degrees(previous) % 360, "to_deg": math.degrees(ev.course) % 360,
                 "change_deg": math.degrees(change)}
        if abs(change) > 1e-9 and mask.sum() > 2:
            m = step_metrics(t[mask], heading[mask], states.rate[mask], states.steering[mask], previous, ev.course, ev.time,
                             info.time_scale, info.energy_loss)
            entry.update(m.as_dict_deg())
        changes.append(entry)
        previous = ev.course
    roll = states.roll
    roll_stats = None
    if not np.all(np.isnan(roll)):
        half = t >= t[-1] / 2
        roll_stats = {"rms_deg": float(np.degrees(np.sqrt(np.mean(roll**2)))), "max_abs_deg": float(np.degrees(np.max(np.abs(roll)))),
                      "rms_second_half_deg": float(np.degrees(np.sqrt(np.mean(roll[half] ** 2))))}
    return {"course_changes": changes, "routes": routes, "roll": roll_stats, "sim_time_logged_s": float(t[-1]), "states_logged": len(states)}


def _routes_logged(log: Path) -> bool:
    from ship_bridge.bag import scan_log

    counts = scan_log(log).counts
    return bool(counts.get(T.ROUTE.name) or counts.get(T.NMEA_ROUTE.name))
