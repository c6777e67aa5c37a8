"""The autopilot node: gyro state and the console's order in, PD steering command (paper 1, eq. 4) out.

Plumbing around :class:`ship_autopilot.core.AutopilotCore` (engagement, course, stamp policy,
gyro watchdog, alarms): messages are bounded and validated (:mod:`ship_msgs.convert`), handed to
the core, and its reply published. Driven by ``/ship/state`` messages (one command per state,
stamped with the state's stamp), not by sim-time timers, which skip ticks above real time on
these machines; the node reads no ``/clock``. States and orders without the run's tag
(:mod:`ship_msgs.auth`) are not the graph's: not answered, alarmed (``foreign_input``). Its
commands and announcements carry the tag.

Track mode: a route from the scenario (at the graph's start) or on ``/bridge/route`` (``nav_msgs/Path``
in ``odom_ned``) puts the core on track control; the state's ``north``/``east`` joints are its
position. A restarted autopilot comes up in heading mode on the course in force, as a real one does.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Optional, Sequence

from ship_autopilot.core import ENGAGE_WAIT, AutopilotCore, Nav, Reply, settings_from, settings_mapping
from ship_autopilot.pd import PDGains, load_gains
from ship_autopilot.reference import TurnRateReference
from ship_autopilot.supervision import AutopilotConfig
from ship_base.alarms import AlarmName, Throttle
from ship_base.config import ConfigError, load_file, resolve
from ship_base.units import NS
from ship_msgs import params, rosenv
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey

#: Wall s a restarted autopilot waits for the course in force (the console's latched order, delivered on matching).
RESTART_ENGAGE_WAIT = 30.0

#: The autopilot's run-time parameters: the keys of its gains and settings files.
PARAMS = (
    params.Param("gains.kp", "proportional gain Kp of eq. 4 [rad of steering per rad of heading error]", within=PDGains),
    params.Param("gains.kd_s", "derivative gain Kd of eq. 4 [s]: rad of steering per rad/s of yaw rate", within=PDGains),
    params.Param("turn_rate.max_rate_deg_min", "rate of turn limit of the course reference [deg/min], 5..500; 0: the setpoint is "
                 "stepped, as in paper 1"),  # no descriptor range: 0 is outside it
    params.Param("turn_rate.time_constant_s", "time constant of the reference's final approach to the new course [s]", within=TurnRateReference),
    params.Param("turn_rate.max_accel_deg_s2", "limit of the reference's change of rate of turn [deg/s^2]; 0: none", within=TurnRateReference),
    params.Param("off_heading_limit_deg", "off-heading alarm threshold [deg]", within=AutopilotConfig),
    params.Param("gyro_timeout_s", "sim time without a valid gyro state before the alarm and midships [s]", within=AutopilotConfig),
)

#: What the autopilot only reports (read-only, declared by :meth:`AutopilotNode.__init__`; a parameters file's are ignored).
INFO_PARAMS = ("steering_joint", "graph_id")


class AutopilotNode:
    """ROS wrapper around an :class:`AutopilotCore`.

    Parameters
    ----------
    core : AutopilotCore
    steering_joint : str
        Actuator name in the command (``rudder``; ``pod`` on the cruise ship).
    graph_id : str
        This graph's name (the frame_id prefix).
    key : LinkKey
        The run's key: states and orders must carry its tag; commands and announcements are signed with it.
    wait_for : sequence of str
        Nodes that must subscribe to the command topic before the autopilot listens to the state, so
        its first answer reaches the plant and the recorder (empty: listen at once).
    wait_for_course : bool
        Once connected, wait up to the core's ``engage_wait`` for the course in force before
        engaging (a restarted autopilot: the console's latched order).
    controllers : sequence of str
        The run's controllers (who may publish the command topics; others are alarmed).
    settings : dict, optional
        The run-time mapping (:func:`ship_autopilot.core.settings_mapping`): its settings become ROS
        parameters (:data:`PARAMS`); None: no parameters (tests).
    measured : bool
        Read the instruments (``/sensors/measurements``, through the core's wave filter) instead of the
        plant's true ``/ship/state``.
    context : rclpy.Context, optional
    """

    def __init__(self, core: AutopilotCore, steering_joint: str, graph_id: str, key: LinkKey, wait_for: Sequence[str] = (),
                 wait_for_course: bool = False, controllers: Sequence[str] = (T.AUTOPILOT,), settings: Optional[dict] = None,
                 measured: bool = False, context=None):
        from rclpy.clock import Clock, ClockType
        from rclpy.node import Node

        from ship_msgs import convert

        self.conv = convert
        self.core = core
        self.joint = (steering_joint,)
        self.frame = T.graph_frame(graph_id)
        self.key = key
        self.node = Node(T.AUTOPILOT, context=context)
        self.log = self.node.get_logger()
        self._throttle = Throttle()
        self.foreign = 0
        self.cpu = rosenv.CpuMeter()
        self.pub_command = rosenv.publisher(self.node, T.RUDDER_COMMAND)
        self.pub_set_course = rosenv.publisher(self.node, T.SET_COURSE)
        self.pub_diag = rosenv.publisher(self.node, T.DIAGNOSTICS)
        self.pub_xte = rosenv.publisher(self.node, T.XTE_M)
        self.route_frames = (T.WORLD_FRAME, T.world_frame(graph_id))
        rosenv.subscribe(self.node, T.ROUTE, self._on_route, qos=T.ROUTE.qos.subscriber())
        rosenv.subscribe(self.node, T.COURSE_ORDER, self._on_order, raw=True, qos=T.COURSE_ORDER.qos.subscriber(T.INBOUND_DEPTH))
        self.watch = rosenv.GraphWatch(self.node, self.core.panel, controllers)
        self.params: Optional[params.ParamSet] = None
        if settings is None:
            self.node.add_on_set_parameters_callback(rosenv.parameter_guard())
        else:
            self.params = params.ParamSet(PARAMS, settings, settings_from, lambda gc: self.core.reconfigure(*gc), clock=lambda: self.core.now_ns / NS)
            params.declare(self.node, self.params)
            params.declare_info(self.node, "steering_joint", steering_joint, "the actuator this autopilot commands")
            params.declare_info(self.node, "graph_id", graph_id, "this graph's identity (frame_id prefix)")
        self.wait_for = tuple(wait_for)
        self.wait_for_course = wait_for_course
        self._input = (T.MEASUREMENTS, self._on_measurement) if measured else (T.STATE, self._on_state)
        self._state_sub = None
        self._listen_timer = self.node.create_timer(0.02, self._maybe_listen, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._maybe_listen()

    @property
    def rejected(self) -> int:
        return self.core.rejected

    def _maybe_listen(self) -> None:
        if self._state_sub is not None:
            return
        matched = rosenv.readers_present(self.pub_command, self.node, self.wait_for)
        if self.core.may_listen(time.monotonic(), matched, waiting=self.wait_for_course):
            self._state_sub = rosenv.subscribe(self.node, *self._input, raw=True)
            self._listen_timer.cancel()

    def _send(self, reply: Reply) -> None:
        if reply.announce is not None:  # before the command: a lockstep plant waits for it before the next state
            self.pub_set_course.publish(self.conv.signed_joint_state(self.key, T.SET_COURSE.name, reply.announce_ns, self.frame, ("course",),
                                                                     (reply.announce % (2 * math.pi),)))
        if reply.command is not None:
            self.pub_command.publish(self.conv.signed_joint_state(self.key, T.RUDDER_COMMAND.name, reply.stamp_ns, self.frame, self.joint,
                                                                  (reply.command,)))
        if reply.cross_track is not None and reply.stamp_ns % NS == 0:  # the human edge, once per sim second
            self.pub_xte.publish(self.conv.cdr.encode_float64(reply.cross_track))
        if self.core.timeline.last is None:
            return  # no sim time yet: the alarms wait in the panel for the first state
        due = self.core.panel.due(self.core.now_ns * 1e-9)
        if due:
            self.pub_diag.publish(self.conv.signed_diagnostics(self.key, self.core.now_ns, due, self.frame))

    def _warn(self, text: str) -> None:
        if self._throttle.ready():
            self.log.warning(f"{text} ({self.core.rejected} rejected so far)")

    def _on_order(self, data: bytes) -> None:
        """The console's order (signed): the course in force."""
        try:
            ns, _, joints = self.conv.parse_joint_state(data, required=("course",), key=self.key, topic=T.COURSE_ORDER.name)
            course = joints["course"][0]
            if not 0.0 <= course < 2 * math.pi:
                raise self.conv.InvalidMessage(f"course order {course!r} rad is not within 0..2 pi")
        except self.conv.Unauthenticated as exc:
            self.foreign += 1
            self.core.foreign_input(T.COURSE_ORDER.name, str(exc), self.foreign)
            self._warn(f"refused course order: {exc}")
            self._send(Reply())
            return
        except self.conv.InvalidMessage as exc:
            self.core.reject("course order", str(exc))
            self._warn(f"rejected course order: {exc}; keeping the last good one")
            self._send(Reply())
            return
        self._send(self.core.set_course(course, ns))

    def _on_route(self, msg) -> None:
        try:
            waypoints = self.conv.read_route(msg, self.route_frames)
        except self.conv.InvalidMessage as exc:
            self.core.reject("route", str(exc))
            self._warn(f"rejected route: {exc}; keeping the mode and course in force")
            self._send(Reply())
            return
        rejected = self.core.rejected
        self._send(self.core.set_route(waypoints))
        if self.core.rejected > rejected:
            self._warn("rejected route (see /diagnostics rejected_input); keeping the mode and course in force")
        else:
            self.log.info(f"route of {len(waypoints)} waypoints: track mode" if waypoints else "empty route: heading mode")

    def _on_state(self, data: bytes) -> None:
        self.cpu.tick()
        try:
            ns, _, joints = self.conv.parse_joint_state(data, required=("yaw",), key=self.key, topic=T.STATE.name)
        except self.conv.Unauthenticated as exc:  # not the plant's: not answered
            self.foreign += 1
            self.core.foreign_input(T.STATE.name, str(exc), self.foreign)
            self._warn(f"refused gyro state: {exc}")
            self._send(Reply())
            return
        except self.conv.InvalidMessage as exc:  # the plant's, signed, but not a valid gyro state: answered with the held command
            sec, nanosec, _ = self.conv.cdr.header(data)
            self._warn(f"rejected gyro state: {exc}")
            self._send(self.core.invalid_state(sec * NS + nanosec, str(exc)))
            return
        heading, rate = joints["yaw"]
        if math.isnan(rate):
            self._warn("rejected gyro state: the yaw joint carries no velocity (yaw rate)")
            self._send(self.core.invalid_state(ns, "yaw joint carries no velocity (yaw rate)"))
            return
        nav = None
        if "north" in joints and "east" in joints:
            (north, north_dot), (east, east_dot) = joints["north"], joints["east"]
            if math.isfinite(north_dot) and math.isfinite(east_dot):
                nav = Nav(north, east, north_dot, east_dot)
        self._send(self.core.state(ns, heading, rate, nav))

    def _on_measurement(self, data: bytes) -> None:
        """The instruments' readout (signed): heading, rate of turn and the steering angle; position and velocity over ground."""
        self.cpu.tick()
        steering = self.joint[0]
        try:
            ns, _, joints = self.conv.parse_joint_state(data, required=(steering,), key=self.key, topic=T.MEASUREMENTS.name)
            value = lambda name: joints[name][0] if name in joints else None  # noqa: E731  (absent: no new value)
            heading, rate = value("heading"), value("rate_of_turn")
            if heading is not None and not 0.0 <= heading < 2 * math.pi:
                raise self.conv.InvalidMessage(f"heading {heading!r} rad is not within 0..2 pi")
        except self.conv.Unauthenticated as exc:
            self.foreign += 1
            self.core.foreign_input(T.MEASUREMENTS.name, str(exc), self.foreign)
            self._warn(f"refused measurements: {exc}")
            self._send(Reply())
            return
        except self.conv.InvalidMessage as exc:
            sec, nanosec, _ = self.conv.cdr.header(data)
            self._warn(f"rejected measurements: {exc}")
            self._send(self.core.invalid_state(sec * NS + nanosec, str(exc)))
            return
        nav = None
        fix = [value(n) for n in ("north", "east", "course_over_ground", "speed_over_ground")]
        if None not in fix:
            north, east, course, speed = fix
            nav = Nav(north, east, speed * math.cos(course), speed * math.sin(course))
        self._send(self.core.measured(ns, heading, rate, joints[steering][0], nav))

    def stats(self) -> dict:
        """What the autopilot saw, for bringup's summary."""
        return {"rejected": self.core.rejected, "foreign_inputs": self.foreign, "alarms_raised": dict(self.core.panel.raised_count),
                "parameters": self.params.values() if self.params else None,
                "parameter_changes": self.params.changes if self.params else [], "cpu": self.cpu.summary()}



def load_autopilot(gains_name: str, config_name: str, steering_limit: float, sample_period: float,
                   engage_wait: float = ENGAGE_WAIT, speed: Optional[float] = None) -> tuple[AutopilotCore, Optional[str]]:
    """The core from the run's gains and settings; invalid gains give a core without gains and the reason.

    Raises
    ------
    ConfigError
        The settings file is invalid (the node cannot run without them).
    """
    config = load_file(AutopilotConfig, resolve(config_name, "autopilot"))
    problem = None
    try:
        gains: Optional[PDGains] = load_gains(gains_name)
    except ConfigError as exc:  # run, but hold midships and raise the alarm: the bridge must see it
        gains, problem = None, str(exc)
    return AutopilotCore(gains, steering_limit, config, sample_period, engage_wait, speed), problem


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m ship_autopilot.node --run RUN.yaml``."""
    parser = argparse.ArgumentParser(prog="ship_autopilot.node", description="PD heading autopilot (paper 1, eq. 4).")
    parser.add_argument("--run", required=True, help="run file written by bringup (scenario, gains, settings, graph identity)")
    parser.add_argument("--wait-for", nargs="*", default=[T.PLANT, T.RECORDER], help="nodes that must read the command topic before "
                        "the autopilot listens (default: plant recorder)")
    parser.add_argument("--restarted", action="store_true", help="a restart: wait longer for the course in force (the console's latched order)")
    parser.add_argument("--stats", type=Path, help="write what the node saw as JSON here at exit")
    args, ros_args = parser.parse_known_args(argv)

    rosenv.configure()
    try:
        key = rosenv.link_key()
        from ship_sim.scenario import load_run
        from ship_sim.vessel import vessel_info

        spec = load_run(args.run)
        info = vessel_info(spec.scenario.vessel, spec.scenario.speed_kn)
        core, problem = load_autopilot(spec.scenario.gains, spec.scenario.autopilot, info.steering_limit, info.sample_period,
                                       RESTART_ENGAGE_WAIT, info.speed)
        route = spec.scenario.track_route()
        if route is not None and not args.restarted:
            core.set_route(route.waypoints)
            if core.track is None:
                raise ConfigError(f"{args.run}: route: refused by the autopilot ({spec.scenario.autopilot} settings): "
                                  f"{core.panel.active[AlarmName.REJECTED_INPUT].message}")
        settings = settings_mapping(spec.scenario.gains, spec.scenario.autopilot)
        if spec.scenario.measured:  # the instruments: steer through the settings' wave filter on their noises and the run's sea
            from ship_autopilot.heading_filter import build_filter, sea_peak_frequency
            from ship_sensors.suite import load_suite

            core.heading_filter = build_filter(core.config.wave_filter, load_suite(spec.scenario.sensors), info.sample_period,
                                               sea_peak_frequency(spec.scenario.waves, info.speed))
    except ConfigError as exc:
        print(f"autopilot: {exc}", file=sys.stderr)
        return 2
    if problem:
        print(f"autopilot: {problem}; no valid gains, rudder held midships", file=sys.stderr)

    def make() -> AutopilotNode:
        ap = AutopilotNode(core, info.steering_joint, spec.graph_id, key, args.wait_for, wait_for_course=args.restarted,
                           controllers=spec.scenario.controllers, settings=settings, measured=spec.scenario.measured)
        if core.gains is not None:
            ap.log.info(f"gains kp={core.gains.kp:g} kd={core.gains.kd:g} s; steering {info.steering_joint} "
                        f"limit {math.degrees(info.steering_limit):g} deg")
        return ap

    try:
        rosenv.run_node(make, ros_args, stats=args.stats)
    except ConfigError as exc:  # a parameters file with a bad value
        print(f"autopilot: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
