"""The NMEA 0183 gateway node: the ship on a chart plotter's connection, and the plotter's orders into the graph.

``bringup --nmea udp://127.0.0.1:10110`` (or ``tcp://...``, repeatable) starts it as a process of the
graph. Plumbing around :mod:`ship_nmea.gateway` (what goes out at which state, what each input
does, the alerts) and :mod:`ship_bridge.nmea_io` (the sockets):

* **Out**, on every state of the ship (:data:`SOURCE`): the sentences due at its sim time, then the
  ALR of the alarms the graph published on ``/diagnostics`` (its own signed messages only).
* **In**, from a timer: the input lines within a time budget per tick (:data:`INPUT_BUDGET`; the
  rest waits in the kernel's buffers), each counted and alarmed by the core; the orders go out
  on the gateway's own signed links: a heading on ``/nmea/course_order`` (the console makes it the
  course in force, in the log as the NMEA side's), a leg on ``/nmea/route`` (the autopilot's track
  mode). An order waits until its readers (and the recorder) read the link.

The gateway is a member of the graph: it reads the graph's links with the run's key (a state
without the tag is not shown to the plotter) and signs what it writes.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Sequence

from ship_base.config import ConfigError, load_file, resolve
from ship_base.geodesy import DEFAULT_DATUM, Datum
from ship_base.units import NS
from ship_bridge.nmea_io import NmeaSockets, Overlong, endpoint_arg
from ship_msgs import rosenv
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey
from ship_runtime.cpu import CpuMeter
from ship_runtime.process import node_main
from ship_nmea.gateway import AlertBoard, AutopilotReport, GatewayConfig, Instruments, sentences_at
from ship_nmea.plotter_input import HeadingOrder, InputCore

#: Wall s of input work per timer tick at most (the tick is every :data:`TICK` s: the input takes at most a quarter of a core).
INPUT_BUDGET = 0.005
TICK = 0.02
#: Wall s after the autopilot's last cross-track error (it publishes one a sim second in track mode) that HTD still says
#: track mode, unless the autopilot announces a course meanwhile (an order, which leaves track mode; or a new leg, followed by
#: the next error). Wall time: a host that holds the gateway back a moment does not flip the mode at 20x real time.
TRACK_MODE_HOLD = 2.0


@dataclass(frozen=True)
class Source:
    """Where the instruments' values come from: a topic of the graph and its reader."""

    topic: T.Topic
    read: Callable[[dict, object], Instruments]  # (joints, VesselInfo) -> Instruments


def truth(joints: dict, info) -> Instruments:
    """The instruments as the plant's signed ``/ship/state`` has the ship: the truth, no sensor errors.

    The speed through the water is the vessel's surge speed (constant in both models); pitch is
    not modelled (a null field).
    """
    (heading, rate), (north, north_dot), (east, east_dot) = joints["yaw"], joints["north"], joints["east"]
    actuators = tuple((name.upper(), joints[name][0]) for name in ("fin", "pod") if name in joints and name != info.steering_joint)
    return Instruments(heading=heading, rate_of_turn=rate, north=north, east=east, sog=math.hypot(north_dot, east_dot),
                       cog=math.atan2(east_dot, north_dot), stw=info.speed, steering=joints[info.steering_joint][0],
                       actuators=actuators, roll=joints["roll"][0] if "roll" in joints else None)


#: The one place that says where the sentences' values come from (a sensors topic, when the graph has one, goes here).
SOURCE = Source(T.STATE, truth)


class GatewayNode:
    """ROS wrapper around the gateway's core and its sockets.

    Parameters
    ----------
    sockets : NmeaSockets
    config : GatewayConfig
    info : VesselInfo
    autopilot : AutopilotConfig or None
        The autopilot's settings (HTD's limits); None: no autopilot in the run (no HTD).
    datum : Datum
    graph_id : str
    key : LinkKey
    context : rclpy.Context, optional
    """

    def __init__(self, sockets: NmeaSockets, config: GatewayConfig, info, autopilot, datum: Datum, graph_id: str, key: LinkKey,
                 context=None):
        from rclpy.clock import Clock, ClockType
        from rclpy.node import Node

        from ship_msgs import convert, routes

        self.conv = convert
        self.routes = routes
        self.sockets = sockets
        self.config = config
        self.info = info
        self.ap_config = autopilot
        self.datum = datum
        self.key = key
        self.frame = T.graph_frame(graph_id)
        self.node = Node(T.NMEA, context=context)
        self.log = self.node.get_logger()
        self.core = InputCore(config, datum)
        self.alerts = AlertBoard(config.alarm_repeat)
        self.now_ns: Optional[int] = None  # sim time of the latest state
        self.set_course: Optional[float] = None
        self.command: Optional[float] = None
        self._xte_wall = -math.inf  # wall time of the autopilot's last cross-track error
        self._autopilot_alarms: set[str] = set()
        self.foreign = 0
        self.cpu = CpuMeter()
        self.pub_order = rosenv.publisher(self.node, T.NMEA_ORDER)
        self.pub_route = rosenv.publisher(self.node, T.NMEA_ROUTE)
        self.pub_diag = rosenv.publisher(self.node, T.DIAGNOSTICS)
        rosenv.subscribe(self.node, SOURCE.topic, self._on_state, raw=True)
        rosenv.subscribe(self.node, T.SET_COURSE, self._on_set_course, raw=True)
        rosenv.subscribe(self.node, T.RUDDER_COMMAND, self._on_command, raw=True)
        rosenv.subscribe(self.node, T.XTE_M, self._on_cross_track, raw=True)
        rosenv.subscribe(self.node, T.DIAGNOSTICS, self._on_diagnostics, raw=True, qos=T.DIAGNOSTICS.qos.subscriber(T.INBOUND_DEPTH))
        self.node.add_on_set_parameters_callback(rosenv.parameter_guard())
        self._timer = self.node.create_timer(TICK, self._tick, clock=Clock(clock_type=ClockType.STEADY_TIME))

    # ---- the graph's messages --------------------------------------------------------------
    def _signed(self, topic: T.Topic, data: bytes, required=()) -> Optional[tuple[int, dict]]:
        """Stamp and joints of a message of the graph's own on ``topic``; None (counted) for any other."""
        try:
            ns, _, joints = self.conv.parse_joint_state(data, required, key=self.key, topic=topic.name)
        except self.conv.InvalidMessage:
            self.foreign += 1
            return None
        return ns, joints

    def _on_state(self, data: bytes) -> None:
        self.cpu.tick()
        got = self._signed(SOURCE.topic, data, ("yaw", "north", "east", self.info.steering_joint))
        if got is None:
            return
        ns, joints = got
        if self.now_ns is not None and ns <= self.now_ns:
            return  # the stream goes forward: a state seen before (a restarted plant's, a replay) is not sent again
        self.now_ns = ns
        lines = sentences_at(ns, SOURCE.read(joints, self.info), self.config, self.datum, self._report())
        self.sockets.send(lines + self.alerts.due(ns / NS))
        self._publish_alarms()

    def _report(self) -> Optional[AutopilotReport]:
        c = self.ap_config
        if c is None:
            return None
        track = time.monotonic() - self._xte_wall <= TRACK_MODE_HOLD
        return AutopilotReport(track_mode=track, set_course=self.set_course, command=self.command, steering_limit=self.info.steering_limit,
                               off_heading_limit=c.off_heading_limit, turn_rate=c.turn_rate.max_rate if c.turn_rate else None,
                               off_track_limit=c.track_limits.cross_track, off_heading="autopilot/off_heading" in self._autopilot_alarms,
                               off_track="autopilot/cross_track" in self._autopilot_alarms)

    def _on_set_course(self, data: bytes) -> None:
        got = self._signed(T.SET_COURSE, data, ("course",))
        if got is not None:
            self.set_course = got[1]["course"][0]
            self.core.announced(self.set_course)
            self._xte_wall = -math.inf  # track mode again from the next cross-track error (a new leg), not after an order

    def _on_command(self, data: bytes) -> None:
        got = self._signed(T.RUDDER_COMMAND, data, (self.info.steering_joint,))
        if got is not None:
            self.command = got[1][self.info.steering_joint][0]

    def _on_cross_track(self, data: bytes) -> None:
        self._xte_wall = time.monotonic()

    def _on_diagnostics(self, data: bytes) -> None:
        """The graph's alarms (its own signed messages only; the gateway's own come from its panel) as ALR."""
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.serialization import deserialize_message

        plain = self.conv.untagged_diagnostics(data, self.key)
        if plain is None or self.now_ns is None:
            return
        alarms = [a for a in self.conv.read_diagnostics(deserialize_message(plain, DiagnosticArray)) if not a[0].startswith(f"{T.NMEA}/")]
        for name, level, _ in alarms:
            (self._autopilot_alarms.add if level else self._autopilot_alarms.discard)(name)
        self.sockets.send(self.alerts.update(self.now_ns / NS, alarms))

    def _publish_alarms(self) -> None:
        due = self.core.panel.due(self.now_ns / NS)
        if due:
            self.pub_diag.publish(self.conv.signed_diagnostics(self.key, self.now_ns, due, self.frame))
            self.sockets.send(self.alerts.update(self.now_ns / NS, [(a.name, int(a.level), a.message) for a in due]))

    # ---- the plotter's lines --------------------------------------------------------------
    def _tick(self) -> None:
        """Input within the budget, then the order due (once its link has its readers)."""
        start = time.monotonic()
        t = 0.0 if self.now_ns is None else self.now_ns / NS
        for i, (peer, line) in enumerate(self.sockets.lines()):
            if isinstance(line, Overlong):
                self.core.overlong(line.size, start, t)
            else:
                self.core.line(line, start, t, peer)
            if i % 16 == 15 and time.monotonic() - start > INPUT_BUDGET:
                break
        now = time.monotonic()
        self.core.tick(now, t)
        if self.now_ns is not None and self._ready(self.core.pending):
            order = self.core.take(now)
            if isinstance(order, HeadingOrder):
                self.log.info(f"NMEA heading order {math.degrees(order.course):.1f} deg")
                self.pub_order.publish(self.conv.signed_joint_state(self.key, T.NMEA_ORDER.name, self.now_ns, self.frame, ("course",),
                                                                    (order.course,)))
            elif order is not None:
                self.log.info(f"NMEA leg to {order.destination_id!r} on {math.degrees(order.bearing) % 360:.1f} deg")
                names, values = self.routes.route_joints((order.origin, order.destination))
                self.pub_route.publish(self.conv.signed_joint_state(self.key, T.NMEA_ROUTE.name, self.now_ns, self.frame, names, values))
        if self.now_ns is not None:
            self._publish_alarms()
        self.sockets.flush()

    def _ready(self, order) -> bool:
        """Whether the link of ``order`` has its readers (a volatile link: an order before them would be lost)."""
        if order is None:
            return False
        if isinstance(order, HeadingOrder):
            return rosenv.readers_present(self.pub_order, self.node, (T.PLANT, T.RECORDER))
        return rosenv.readers_present(self.pub_route, self.node, (T.AUTOPILOT, T.RECORDER))

    def stats(self) -> dict:
        """What the gateway sent and took, for bringup's summary."""
        return {"rejected": self.core.rejected, "input": self.core.stats(), "sockets": dict(self.sockets.stats), "foreign_inputs": self.foreign,
                "alarms_raised": dict(self.core.panel.raised_count), "alr_numbers": dict(self.alerts.numbers), "cpu": self.cpu.summary()}


def load_gateway_config(name: str, sample_period: float) -> GatewayConfig:
    """``config/nmea/<name>.yaml`` (or a path), its periods checked against the vessel's control period.

    Raises
    ------
    ConfigError
    """
    path = resolve(name, "nmea")
    config = load_file(GatewayConfig, path)
    try:
        config.check_periods(sample_period)
    except ValueError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return config


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m ship_bridge.nmea_gateway --run RUN.yaml --endpoint udp://127.0.0.1:10110``."""
    parser = argparse.ArgumentParser(prog="ship_bridge.nmea_gateway", description="The NMEA 0183 gateway (IEC 61162-1 over UDP/TCP).")
    parser.add_argument("--run", type=Path, required=True, help="run file written by bringup")
    parser.add_argument("--endpoint", type=endpoint_arg, action="append", required=True, help="udp://HOST:PORT or tcp://HOST:PORT (repeatable)")
    parser.add_argument("--config", default="gateway", help="rates and input limits: a name in config/nmea or a path (default gateway)")
    parser.add_argument("--stats", type=Path, help="write what the gateway sent and took as JSON here at exit")
    args, ros_args = parser.parse_known_args(argv)

    with ExitStack() as closing:  # the sockets are closed however the node ends

        def prepare(key: LinkKey):
            from ship_autopilot.supervision import AutopilotConfig
            from ship_sim.scenario import load_run
            from ship_sim.vessel import vessel_info

            spec = load_run(args.run)
            s = spec.scenario
            info = vessel_info(s.vessel, s.speed_kn)
            config = load_gateway_config(args.config, info.sample_period)
            autopilot = load_file(AutopilotConfig, resolve(s.autopilot, "autopilot")) if T.AUTOPILOT in s.controllers else None
            datum = s.datum or DEFAULT_DATUM
            try:
                opened = NmeaSockets(args.endpoint, config.max_clients)  # before the gate: a port in use stops the gateway at once
            except ValueError as exc:
                raise ConfigError(str(exc)) from None
            closing.callback(opened.close)
            return lambda: GatewayNode(opened, config, info, autopilot, datum, spec.graph_id, key)

        return node_main(T.NMEA, prepare, ros_args, stats=args.stats)


if __name__ == "__main__":
    sys.exit(main())
