"""The autopilot node: gyro state and the console's order in, PD steering command (paper 1, eq. 4) out.

Plumbing around :class:`ship_autopilot.core.AutopilotCore` (engagement, course, stamp policy,
gyro watchdog, alarms): messages are bounded and validated (:mod:`ship_msgs.convert`), handed to
the core, and its reply published. Driven by ``/ship/state`` messages (one command per state,
stamped with the state's stamp), not by sim-time timers, which skip ticks above real time on
these machines; the node reads no ``/clock``. States and orders without the run's tag
(:mod:`ship_msgs.auth`) are not the graph's: not answered, alarmed (``foreign_input``). Its
commands and announcements carry the tag.

Track mode: a route from the scenario (at the graph's start), on ``/bridge/route`` (``nav_msgs/Path``
in ``odom_ned``) or from the NMEA gateway on its signed ``/nmea/route`` (a chart plotter's leg) puts
the core on track control; the state's ``north``/``east`` joints are its position. A restarted
autopilot comes up in heading mode on the course in force, as a real one does.

Autotune (:mod:`ship_autopilot.autotune`, the ore carrier): ``ros2 param set /autopilot autotune.run true``
orders one, ``false`` aborts it; the core decides. Its phase, where it is and its result are reported in
``autotune.phase``, ``autotune.detail`` and ``autotune.result`` (``ros2 param get``; a set is refused), on
``/diagnostics`` (``autopilot/autotune``) and so on the status line; the new gains in ``gains.kp``, ``gains.kd_s``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Optional, Sequence

from ship_autopilot.core import AutopilotCore, Nav, Reply
from ship_autopilot.setup import load_autopilot, settings_from, settings_mapping
from ship_autopilot.pd import PDGains
from ship_autopilot.reference import TurnRateReference
from ship_autopilot.supervision import AutopilotConfig
from ship_base.alarms import AlarmName, Throttle
from ship_base.config import ConfigError
from ship_base.units import NS
from ship_msgs import params, rosenv
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey
from ship_runtime.cpu import CpuMeter
from ship_runtime.process import node_main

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

#: Sim seconds between two reports of an autotune's progress within one phase.
REPORT_PERIOD = 10.0
#: The autotune's parameters: the order (``run``: true starts, false aborts), the next one's zigzag, and what it reports.
AUTOTUNE_RUN, AUTOTUNE_REVERSALS = "autotune.run", "autotune.reversals"
REVERSALS = (3, 20)  # the range of AutotuneSettings.reversals (its module, scipy's optimisers, is imported only where it runs)
AUTOTUNE_REPORTS = {"autotune.phase": "where the autotune is: idle, steadying, zigzag, identifying, tuning, switching, done, refused, aborted",
                    "autotune.detail": "what the autotune is doing, or how it ended", "autotune.result": "the last autotune's result"}

#: What the autopilot only reports (read-only, declared by :meth:`AutopilotNode.__init__`; a parameters file's are ignored).
#: An autotune is ordered while the ship sails, never from a file.
INFO_PARAMS = ("steering_joint", "graph_id", AUTOTUNE_RUN, AUTOTUNE_REVERSALS, *AUTOTUNE_REPORTS)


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
        The run-time mapping (:func:`ship_autopilot.setup.settings_mapping`): its settings become ROS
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

        from ship_msgs import convert, routes

        self.conv = convert
        self.routes = routes
        self.core = core
        self.joint = (steering_joint,)
        self.frame = T.graph_frame(graph_id)
        self.key = key
        self.node = Node(T.AUTOPILOT, context=context)
        self.log = self.node.get_logger()
        self._throttle = Throttle()
        self.foreign = 0
        self.cpu = CpuMeter()
        self.pub_command = rosenv.publisher(self.node, T.RUDDER_COMMAND)
        self.pub_set_course = rosenv.publisher(self.node, T.SET_COURSE)
        self.pub_diag = rosenv.publisher(self.node, T.DIAGNOSTICS)
        self.pub_xte = rosenv.publisher(self.node, T.XTE_M)
        self.route_frames = (T.WORLD_FRAME, T.world_frame(graph_id))
        rosenv.subscribe(self.node, T.ROUTE, self._on_route, qos=T.ROUTE.qos.subscriber())
        self._nmea_route_ns = -1  # stamp of the last route taken from the NMEA gateway (an older one is a replay)
        rosenv.subscribe(self.node, T.NMEA_ROUTE, self._on_nmea_route, raw=True, qos=T.NMEA_ROUTE.qos.subscriber(T.INBOUND_DEPTH))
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
            self._declare_autotune()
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

    def _foreign(self, topic: T.Topic, what: str, exc: Exception) -> None:
        """A message on ``topic`` without the run's tag: not the graph's own; counted, alarmed, not answered."""
        self.foreign += 1
        self.core.foreign_input(topic.name, str(exc), self.foreign)
        self._warn(f"refused {what}: {exc}")
        self._send(Reply())

    def _on_order(self, data: bytes) -> None:
        """The console's order (signed): the course in force."""
        try:
            ns, course = self.conv.parse_course(data, self.key, T.COURSE_ORDER.name)
        except self.conv.Unauthenticated as exc:
            self._foreign(T.COURSE_ORDER, "course order", exc)
            return
        except self.conv.InvalidMessage as exc:
            self.core.reject("course order", str(exc))
            self._warn(f"rejected course order: {exc}; keeping the last good one")
            self._send(Reply())
            return
        self._send(self.core.set_course(course, ns))

    def _on_route(self, msg) -> None:
        try:
            waypoints = self.routes.read_route(msg, self.route_frames)
        except self.conv.InvalidMessage as exc:
            self._refuse_route(exc)
            return
        self._take_route(waypoints)

    def _on_nmea_route(self, data: bytes) -> None:
        """The NMEA gateway's route (signed): the leg a chart plotter steers, taken as a route on ``/bridge/route``."""
        try:
            ns, _, joints = self.conv.parse_joint_state(data, key=self.key, topic=T.NMEA_ROUTE.name)
            waypoints = self.routes.read_route_joints(joints)
            if ns < self._nmea_route_ns:
                raise self.conv.InvalidMessage(f"NMEA route stamped {ns / NS:.3f} s, before the last one taken: a replay")
        except self.conv.Unauthenticated as exc:
            self._foreign(T.NMEA_ROUTE, "NMEA route", exc)
            return
        except self.conv.InvalidMessage as exc:
            self._refuse_route(exc)
            return
        self._nmea_route_ns = ns
        self._take_route(waypoints)

    def _refuse_route(self, exc: Exception) -> None:
        self.core.reject("route", str(exc))
        self._warn(f"rejected route: {exc}; keeping the mode and course in force")
        self._send(Reply())

    def _take_route(self, waypoints) -> None:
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
            self._foreign(T.STATE, "gyro state", exc)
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
        rudder = joints.get(self.joint[0], (math.nan,))[0]
        self._send(self.core.state(ns, heading, rate, nav, rudder=rudder))
        self._report_autotune()

    # ---- autotune: orders in, reports out (the core decides) ----------------------------------
    def _declare_autotune(self) -> None:
        from rcl_interfaces.msg import IntegerRange, ParameterDescriptor, SetParametersResult

        tuner = self.core.autotune
        self._reporting = False
        # declared with what they report now, and set again only on a change: a set at the start would put a
        # /parameter_events message in the log or not, as discovery goes (a lockstep log repeats to the bit)
        phase, detail = (tuner.status.phase.value, tuner.status.detail) if tuner is not None else ("idle", "no autotune on this vessel")
        self._autotune_seen = (phase, -math.inf, detail)  # (phase, sim time, detail) last reported
        lo, hi = REVERSALS
        reversals = tuner.settings.reversals if tuner is not None else lo
        self.node.declare_parameter(AUTOTUNE_RUN, False, ParameterDescriptor(
            description="true: sail a zigzag about the course in force, identify, tune and switch to the new gains; false: abort "
                        "(the old gains back)"), ignore_override=True)
        self.node.declare_parameter(AUTOTUNE_REVERSALS, reversals, ParameterDescriptor(
            description="rudder reversals of the next autotune's zigzag", integer_range=[IntegerRange(from_value=lo, to_value=hi, step=1)]),
            ignore_override=True)
        initial = {"autotune.phase": phase, "autotune.detail": detail, "autotune.result": ""}
        for name, text in AUTOTUNE_REPORTS.items():
            self.node.declare_parameter(name, initial[name], ParameterDescriptor(description=f"{text} (reported by the autopilot; a set is "
                                                                                               "refused)"), ignore_override=True)

        def on_set(changes) -> SetParametersResult:
            reason = None if self._reporting else self._autotune_order({c.name: c.value for c in changes})
            return SetParametersResult(successful=reason is None, reason=reason or "")

        self.node.add_on_set_parameters_callback(on_set)

    def _autotune_order(self, values: dict) -> Optional[str]:
        """An outside set of the autotune's parameters: the reason it is refused, or None."""
        import dataclasses

        if any(name in values for name in AUTOTUNE_REPORTS):
            return "reported by the autopilot: order an autotune with autotune.run"
        if self.core.autotune is None and (AUTOTUNE_REVERSALS in values or values.get(AUTOTUNE_RUN) is True):
            return self.core.start_autotune()  # the reason there is none
        if AUTOTUNE_REVERSALS in values:
            if self.core.autotune.active:
                return "an autotune is running: it keeps its zigzag"
            self.core.autotune.settings = dataclasses.replace(self.core.autotune.settings, reversals=int(values[AUTOTUNE_REVERSALS]))
        if AUTOTUNE_RUN in values:
            run = values[AUTOTUNE_RUN]
            if not isinstance(run, bool):
                return f"{AUTOTUNE_RUN}: expected true or false, found {run!r}"
            if not run:
                self.core.abort_autotune("abort ordered (autotune.run false)")
                return None
            return self.core.start_autotune()
        return None

    def _report_autotune(self) -> None:
        """The autotune's status into its parameters: at each new phase, and its progress within one at most every
        :data:`REPORT_PERIOD` of sim time (each set is a /parameter_events message)."""
        from rclpy.parameter import Parameter

        tuner = self.core.autotune
        if tuner is None or not self.node.has_parameter(AUTOTUNE_RUN):  # no autotune, or no parameters (tests)
            return
        from ship_autopilot.retune import Phase

        status, now = tuner.status, self.core.now_ns / NS
        last_phase, last_t, last_detail = self._autotune_seen
        if status.phase.value == last_phase and (now - last_t < REPORT_PERIOD or status.detail == last_detail):
            return
        self._autotune_seen = (status.phase.value, now, status.detail)
        values = [Parameter("autotune.phase", value=status.phase.value), Parameter("autotune.detail", value=status.detail),
                  Parameter(AUTOTUNE_RUN, value=tuner.active)]
        if status.result is not None and not tuner.active:
            values.append(Parameter("autotune.result", value=status.result.summary()))
        if status.phase is Phase.DONE:  # the new gains, as ros2 param get shows them
            gains = status.result.gains
            values += [Parameter("gains.kp", value=float(gains.kp)), Parameter("gains.kd_s", value=float(gains.kd))]
        self._reporting = True
        try:
            self.node.set_parameters(values)
        finally:
            self._reporting = False
        if status.result is not None and not tuner.active:
            self.log.info(f"autotune {status.result.summary()}")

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
                "parameter_changes": self.params.changes if self.params else [], "cpu": self.cpu.summary(),
                "autotune": self.core.autotune.result.summary() if self.core.autotune and self.core.autotune.result else None}


def autotune_for(info):
    """The autotune of a vessel whose model the tuner takes (the ore carrier's), its worker a thread; else None."""
    from concurrent.futures import ThreadPoolExecutor

    from ship_sim.ore_carrier import OreCarrierParams

    if not isinstance(info.params, OreCarrierParams):
        return None
    from ship_autopilot.autotune import Autotune

    return Autotune(info.params, sample_period=info.sample_period, executor=ThreadPoolExecutor(1, thread_name_prefix="autotune"))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m ship_autopilot.node --run RUN.yaml``."""
    parser = argparse.ArgumentParser(prog="ship_autopilot.node", description="PD heading autopilot (paper 1, eq. 4).")
    parser.add_argument("--run", required=True, help="run file written by bringup (scenario, gains, settings, graph identity)")
    parser.add_argument("--wait-for", nargs="*", default=[T.PLANT, T.RECORDER], help="nodes that must read the command topic before "
                        "the autopilot listens (default: plant recorder)")
    parser.add_argument("--restarted", action="store_true", help="a restart: wait longer for the course in force (the console's latched order)")
    parser.add_argument("--stats", type=Path, help="write what the node saw as JSON here at exit")
    args, ros_args = parser.parse_known_args(argv)

    def prepare(key: LinkKey):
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
        core.autotune = autotune_for(info)
        if problem:
            print(f"autopilot: {problem}; no valid gains, rudder held midships", file=sys.stderr)

        def make() -> AutopilotNode:
            ap = AutopilotNode(core, info.steering_joint, spec.graph_id, key, args.wait_for, wait_for_course=args.restarted,
                               controllers=spec.scenario.controllers, settings=settings,
                               measured=spec.scenario.measured)
            if core.gains is not None:
                ap.log.info(f"gains kp={core.gains.kp:g} kd={core.gains.kd:g} s; steering {info.steering_joint} "
                            f"limit {math.degrees(info.steering_limit):g} deg")
            return ap

        return make

    return node_main(T.AUTOPILOT, prepare, ros_args, stats=args.stats)


if __name__ == "__main__":
    sys.exit(main())
