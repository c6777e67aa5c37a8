"""The plant node: integrates the vessel, publishes ``/clock`` and the ship's state, takes commands.

Plumbing only: messages in, :class:`~ship_sim.lockstep.PlantProtocol` (the protocol: lockstep,
live stepping, contributions, watchdogs, the console), the plant's transition
(:mod:`ship_sim.plant`), messages out. Every message is bounded and validated before the
protocol sees it (:mod:`ship_msgs.convert`); a command or an announcement without the run's tag
(:mod:`ship_msgs.auth`) is not the graph's own: refused and alarmed (``foreign_input``). The
plant's states and the console's orders carry the tag. Its run-time parameters (the sea, the
current) are :mod:`ship_sim.plant_params`.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Optional, Sequence


from ship_base.alarms import AlarmName, Level, Throttle
from ship_base.units import KNOT, NS
from ship_msgs import params, rosenv
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey
from ship_runtime.cpu import CpuMeter
from ship_runtime.process import node_main
from ship_sim.lockstep import Finished, Integrate, Log, PlantProtocol, PlantRun, PublishState, SendOrder, StartLive
from ship_sim.plant import PlantModel, initial, observe, transition
from ship_sim.plant_params import PlantSea, context_from, sea_mapping, sea_params
from ship_sim.position import NO_CURRENT, Current
from ship_sim.scenario import RunSpec, load_run
from ship_sim.vessel import Vessel, VesselContext, VesselInfo, load_vessel, vessel_info

HUMAN_PERIOD_NS = NS  # /bridge/heading, /bridge/rudder_angle, /bridge/roll_angle, course and speed over ground: once per sim second
COMMAND_ABSURD = math.pi / 2  # any command beyond 90 deg is garbage, not a saturating order [rad]
DELIVER = 30.0  # wall s the plant waits at its end for a recorder that fell behind to take the rest of its history


class PlantNode:
    """ROS wrapper around a :class:`Vessel` and its :class:`PlantProtocol`.

    Parameters
    ----------
    vessel : Vessel
    run : PlantRun
    info : VesselInfo
        The vessel's particulars (which controller owns which actuator).
    graph_id : str
        This graph's name (the ``frame_id`` prefix of every stamped message).
    key : LinkKey
        The run's key: the plant signs its states and orders with it and takes only commands and
        announcements that carry its tag.
    readers : tuple of str
        Nodes that must read ``/ship/state`` before the run starts besides the controllers that read it
        (the recorder).
    sea : dict, optional
        The scenario's ``seed``, its ``waves`` / ``yaw_disturbance`` and ``current`` (raw YAML): they
        become ROS parameters (:func:`ship_sim.plant_params.sea_params`); a change puts the new sea in at the next step.
        None: no parameters (tests).
    start : tuple of float
        (north, east) at t = 0 [m].
    current : Current
        The ocean current at the start (a ``current.*`` parameter changes it).
    measured : bool
        A run with sensors: the sensors node reads ``/ship/state`` for the controllers that read instruments
        (:func:`ship_msgs.topics.state_readers`).
    context : rclpy.Context, optional
        A private context (tests); the default context otherwise.
    """

    def __init__(self, vessel: Vessel, run: PlantRun, info: VesselInfo, graph_id: str, key: LinkKey, readers: Sequence[str] = (),
                 sea: Optional[dict] = None, context=None, start: tuple[float, float] = (0.0, 0.0), current: Current = NO_CURRENT,
                 measured: bool = False):
        from rclpy.node import Node

        from ship_msgs import convert, navigation

        self.conv = convert
        self.navigation = navigation
        self.node = Node(T.PLANT, context=context)
        self.log = self.node.get_logger()
        self.frame = T.graph_frame(graph_id)
        self.world = T.world_frame(graph_id)
        self.key = key
        self.readers = set(readers) | T.state_readers(run.controllers, measured)
        owned = {role: info.actuators_of(role) for role in T.CONTROLLERS}
        self.protocol = PlantProtocol(run, vessel.sample_period, vessel.command_names, owned, time.monotonic())
        self.model = PlantModel(vessel, info.speed, current)  # the model in force; a new sea or current replaces it at a step
        self.state = initial(self.model, run.initial_heading, start)
        self._new_current: Optional[Current] = None
        self.done = False
        self._throttle = Throttle()
        self._bounds = {n: COMMAND_ABSURD for n in vessel.command_names}
        names = vessel.joint_names
        self.joint_names = names + T.POSITION_JOINTS
        self.i_steer = names.index(vessel.steering_joint)
        self.i_roll = names.index("roll") if "roll" in names else None  # roll only where the vessel models it
        pub = lambda topic: rosenv.publisher(self.node, topic)  # noqa: E731
        self.pub_state = pub(T.STATE)
        self.pub_clock = pub(T.CLOCK)
        self.pub_heading = pub(T.HEADING_DEG)
        self.pub_rudder = pub(T.RUDDER_DEG)
        self.pub_roll = pub(T.ROLL_DEG) if self.i_roll is not None else None
        self.pub_odom = pub(T.ODOMETRY)
        self.pub_cog = pub(T.COG_DEG)
        self.pub_sog = pub(T.SOG_KN)
        self.pub_wave = pub(T.WAVE_ELEVATION) if hasattr(vessel, "wave_elevation") else None
        self.pub_order = pub(T.COURSE_ORDER)
        self.pub_diag = pub(T.DIAGNOSTICS)
        deep = lambda topic: topic.qos.subscriber(T.INBOUND_DEPTH)  # noqa: E731  (outsiders may write: count every message)
        for role, controller in T.CONTROLLERS.items():
            rosenv.subscribe(self.node, controller.command, lambda data, r=role: self._on_command(r, data), raw=True,
                             qos=deep(controller.command))
        rosenv.subscribe(self.node, T.SET_COURSE, self._on_set_course, raw=True, qos=deep(T.SET_COURSE))
        rosenv.subscribe(self.node, T.COURSE_SETPOINT, self._on_setpoint, raw=True, qos=deep(T.COURSE_SETPOINT))
        rosenv.subscribe(self.node, T.NMEA_ORDER, self._on_nmea_order, raw=True, qos=deep(T.NMEA_ORDER))
        self.watch = rosenv.GraphWatch(self.node, self.protocol.panel, run.controllers)
        self.info = info
        self._new_vessel: Optional[Vessel] = None  # a sea a parameter asked for, for the next step
        self.seas = 0
        self.params: Optional[params.ParamSet] = None
        self._context: Optional[VesselContext] = None  # the sea the parameters put in service
        if sea is None:
            self.node.add_on_set_parameters_callback(rosenv.parameter_guard())
        else:
            self.params = params.ParamSet(sea_params(info), sea_mapping(info, sea), context_from, self._resea, clock=lambda: self.protocol.t)
            self._context = context_from(self.params.mapping).context
            params.declare(self.node, self.params)
            for name, value, what in (("vessel", info.name, "the vessel"), ("mode", "lockstep" if run.lockstep else "live", "lockstep or live"),
                                      ("rtf", float(run.rtf), "real-time factor of a live run"), ("graph_id", graph_id, "this graph's identity")):
                params.declare_info(self.node, name, value, what)
        self._timer = self.node.create_timer(0.02, self._poll)  # wall clock: connection wait + deadlines
        self._live_timer = None
        self.cpu = CpuMeter()

    @property
    def vessel(self) -> Vessel:
        """The vessel model in service (in the sea of the present step)."""
        return self.model.vessel

    # ---- carrying out the protocol's decisions --------------------------------------------
    def _do(self, decisions) -> None:
        for d in decisions:
            if isinstance(d, Integrate):
                if self._new_vessel is not None:  # the sea a parameter asked for, from this step on
                    self.model, self._new_vessel = replace(self.model, vessel=self._new_vessel), None
                    self.seas += 1
                if self._new_current is not None:
                    self.model, self._new_current = replace(self.model, current=self._new_current), None
                self.state = transition(self.model, self.state, d.u)
            elif isinstance(d, PublishState):
                self._publish_state(d.t_ns)
            elif isinstance(d, SendOrder):
                self.pub_order.publish(self.conv.signed_joint_state(self.key, T.COURSE_ORDER.name, d.t_ns, self.frame, ("course",), (d.course,)))
            elif isinstance(d, Log):
                self._log(d.level, d.text)
            elif isinstance(d, StartLive):
                self._live_timer = self.node.create_timer(d.period, self._live_tick)
            elif isinstance(d, Finished):
                self.done = True
        due = self.protocol.panel.due(self.protocol.t)
        if due:
            self.pub_diag.publish(self.conv.signed_diagnostics(self.key, self.protocol.t_ns, due, self.frame))

    def _log(self, level: Level, text: str) -> None:
        if level == Level.OK:
            self.log.info(text)
        elif level == Level.WARN:
            if self._throttle.ready():  # rejections and timeouts can come in floods
                self.log.warning(text)
        else:
            self.log.error(text)

    def _publish_state(self, t_ns: int) -> None:
        self.cpu.tick()
        obs = observe(self.model, self.state)  # once per state: the plant publishes each state once
        position, velocity = obs.position, obs.velocity
        # the state first: the controllers start on it while the plant publishes the rest (log times are stamps)
        self.pub_state.publish(self.conv.signed_joint_state(self.key, T.STATE.name, t_ns, self.frame, self.joint_names,
                                                            position + [obs.north, obs.east], velocity + [obs.north_dot, obs.east_dot]))
        roll, roll_rate = (0.0, 0.0) if self.i_roll is None else (position[self.i_roll], velocity[self.i_roll])
        self.pub_odom.publish(self.navigation.odometry_bytes(t_ns, self.world, self.frame, obs.north, obs.east, obs.heading, roll,
                                                       self.model.surge, obs.sway, roll_rate, obs.yaw_rate))
        if self.pub_clock.get_subscription_count():  # for outside sim-time tools only: the recorder logs /clock from the state
            self.pub_clock.publish(self.conv.cdr.encode_clock(t_ns))
        if self.pub_wave is not None:
            self.pub_wave.publish(self.conv.cdr.encode_float64(self.vessel.wave_elevation(t_ns / NS)))
        if t_ns % HUMAN_PERIOD_NS == 0:  # the human edge at 1 Hz of sim time: a repeater display, not a data channel
            self.pub_heading.publish(self.conv.degrees_bytes(obs.heading, wrap=True))
            self.pub_rudder.publish(self.conv.degrees_bytes(position[self.i_steer]))
            if self.pub_roll is not None:
                self.pub_roll.publish(self.conv.degrees_bytes(position[self.i_roll]))
            self.pub_cog.publish(self.conv.degrees_bytes(math.atan2(obs.east_dot, obs.north_dot), wrap=True))
            self.pub_sog.publish(self.conv.cdr.encode_float64(math.hypot(obs.north_dot, obs.east_dot) / KNOT))

    # ---- events --------------------------------------------------------------------------
    def _connected(self) -> bool:
        """Every expected reader of /ship/state is there, by node name (an outside reader stands in for none)."""
        listening = {info.node_name for info in self.node.get_subscriptions_info_by_topic(T.STATE.name)}
        return self.readers <= listening

    def _poll(self) -> None:
        self._do(self.protocol.poll(time.monotonic(), self.protocol.started or self._connected()))

    def _live_tick(self) -> None:
        self._do(self.protocol.live_tick(time.monotonic()))

    def _on_command(self, role: str, data: bytes) -> None:
        topic = T.CONTROLLERS[role].command.name
        try:
            ns, _, command = self.conv.parse_command(data, self.vessel.command_names, self._bounds, key=self.key, topic=topic)
        except self.conv.Unauthenticated as exc:
            self._do(self.protocol.reject(role, "unauthenticated", str(exc), alarm=AlarmName.FOREIGN_INPUT))
            return
        except self.conv.InvalidMessage as exc:
            self._do(self.protocol.reject(role, "malformed", str(exc)))
            return
        self._do(self.protocol.command(time.monotonic(), role, ns, command))

    def _on_setpoint(self, data: bytes) -> None:
        """A user's order (the console is the one reader of the topic): the course in force, or refused and alarmed."""
        try:
            course = self.conv.course_from_degrees(self.conv.parse_float64(data))
        except self.conv.InvalidMessage as exc:
            self._do(self.protocol.reject(T.COURSE_SETPOINT.name, "order", str(exc), what="course setpoint on "))
            return
        self._do(self.protocol.setpoint(course))

    def _on_nmea_order(self, data: bytes) -> None:
        """The NMEA gateway's order (signed): the course in force, as a user's setpoint."""
        try:
            ns, course = self.conv.parse_course(data, self.key, T.NMEA_ORDER.name)
        except self.conv.Unauthenticated as exc:
            self._do(self.protocol.reject(T.NMEA_ORDER.name, "unauthenticated", str(exc), alarm=AlarmName.FOREIGN_INPUT, what="order on "))
            return
        except self.conv.InvalidMessage as exc:
            self._do(self.protocol.reject(T.NMEA_ORDER.name, "malformed", str(exc), what="order on "))
            return
        self._do(self.protocol.nmea_order(course, ns))

    def _on_set_course(self, data: bytes) -> None:
        """The autopilot's announcement (signed): in lockstep, the acknowledgement of the officer's order."""
        try:
            ns, _, joints = self.conv.parse_joint_state(data, required=("course",), key=self.key, topic=T.SET_COURSE.name)
        except self.conv.Unauthenticated as exc:
            self._do(self.protocol.reject(T.SET_COURSE.name, "unauthenticated", str(exc), alarm=AlarmName.FOREIGN_INPUT,
                                          what="announcement on "))
            return
        except self.conv.InvalidMessage as exc:
            self._do(self.protocol.reject(T.SET_COURSE.name, "malformed", str(exc), what="announcement on "))
            return
        self._do(self.protocol.announced(time.monotonic(), joints["course"][0], ns))

    def _resea(self, sea: PlantSea) -> None:
        """A new sea, disturbance or current, in force from the next step.

        Realised here, in the parameter callback (some 2 ms for an irregular sea of 400 components,
        its caches warmed by one step): the change is in force from the step after ``ros2 param set``
        returns, at any real-time factor; a live run catches up the few milliseconds. A change of
        the current alone keeps the vessel (and its sea) as it is.
        """
        from ship_sim.vessel import MODELS

        self._new_current = sea.current
        if sea.context == self._context:
            return
        self._context = sea.context
        vessel = MODELS[self.info.model].disturbed(self.vessel, sea.context)
        vessel.step(0.0, vessel.initial_state(), (0.0,) * len(vessel.command_names))  # build the period map here, not mid-step
        self._new_vessel = vessel

    def stats(self) -> dict:
        """Run statistics for bringup's summary (and the CPU the plant spent per step)."""
        return {"vessel": self.vessel.name, **self.protocol.summary(time.monotonic()), "seas": self.seas, "parameters": self.params.values() if self.params else None,
                "parameter_changes": self.params.changes if self.params else [], "cpu": self.cpu.summary()}


def plant_run(spec: RunSpec) -> PlantRun:
    """The plant's part of a run."""
    s = spec.scenario
    return PlantRun(lockstep=spec.lockstep, duration=s.duration, rtf=spec.rtf, controllers=tuple(s.controllers),
                    setpoints=s.setpoints, initial_heading=s.initial_heading)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m ship_sim.node --run RUN.yaml``."""
    parser = argparse.ArgumentParser(prog="ship_sim.node", description="The plant node (vessel dynamics, /clock, /ship/state).")
    parser.add_argument("--run", type=Path, required=True, help="run file written by bringup (scenario, mode, graph identity)")
    parser.add_argument("--readers", nargs="*", default=[T.RECORDER], help="nodes that must read /ship/state before the start "
                        "(besides the controllers; default: the recorder)")
    parser.add_argument("--answer-timeout", type=float, default=6.0, help="wall s to wait for a controller (lockstep, default 6)")
    parser.add_argument("--stats", type=Path, help="write run statistics as JSON here at exit")
    args, ros_args = parser.parse_known_args(argv)

    def prepare(key: LinkKey):
        from ship_base.config import read_yaml

        spec = load_run(args.run)
        s = spec.scenario
        info = vessel_info(s.vessel, s.speed_kn)
        vessel = load_vessel(info, s.vessel_context())
        run = replace(plant_run(spec), answer_timeout=args.answer_timeout)
        sea = read_yaml(args.run)["scenario"]
        return lambda: PlantNode(vessel, run, info, spec.graph_id, key, tuple(args.readers), sea=sea, start=s.start_position,
                                 current=s.current or NO_CURRENT, measured=s.measured)

    return node_main(T.PLANT, prepare, ros_args, done_attr="done", stats=args.stats, deliver=DELIVER)


if __name__ == "__main__":
    sys.exit(main())
