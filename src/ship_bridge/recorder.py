"""The recorder node: every topic of the contract, as received (CDR bytes), into a rosbag2-style MCAP log.

Log times are sim time, read from the bytes without deserialising: a stamped message of this graph
(its ``frame_id`` names the graph, its stamp a valid sim time) is logged at its own stamp; every
other message (unstamped, another graph's, a stamp that is negative or ahead of the graph's time)
at the graph's current sim time, the stamp of its latest ``/ship/state``. That time follows the
states' timeline as the controllers do (:class:`ship_base.stamps.Timeline`): one forged stamp
far ahead does not move it. The log therefore
repeats exactly for the same seed, whatever the CPU did, and no message can make a log time
negative or move it backwards.

``/clock`` carries no identity, and the graph's nodes do not read it. The recorder logs the
plant's ``/clock`` itself, the bytes the plant publishes, right after each state of the graph at
its stamp; the plant publishes it on DDS only while someone else listens (a sim-time node, a
``ros2 topic echo``), which saves a message per step. Any other ``/clock`` seen on the domain is
logged as received, at the graph's time. SIGINT/SIGTERM finish the file and write
``metadata.yaml``; a SIGKILL leaves every finished chunk readable.
"""

from __future__ import annotations

import argparse
import json
import math
import struct
import sys
import time
from pathlib import Path
from typing import Optional, Sequence

from ship_base.stamps import Timeline
from ship_base.units import NS, same_angle
from ship_bridge.bag import BagWriter
from ship_msgs import convert, rosenv
from ship_msgs.cdr import CdrError, decode_float64, encode_clock
from ship_msgs import topics as T

#: Types whose CDR payload starts with a ``std_msgs/Header`` (stamp, frame_id).
HEADER_FIRST = {"sensor_msgs/msg/JointState", "diagnostic_msgs/msg/DiagnosticArray", "nav_msgs/msg/Odometry"}
_TIME = struct.Struct("<iI")
#: Messages held until the graph's first state gives the recorder its time (a restarted recorder's first moments).
MAX_EARLY = 10_000
#: Largest message the recorder writes [bytes]; larger ones (far beyond the contract) are counted in its stats.
RECORD_MAX_BYTES = 1 << 20
#: Largest lag of a stamped message of the graph behind the latest state [ns] (a late answer, not a stale stamp).
MAX_LAG_NS = 60 * NS
#: Largest lead of a stamped message of the graph over the latest state [ns] (a command answers a state).
MAX_LEAD_NS = NS
#: Sim time between the recorder's reports of its progress on /recorder/logged (a lockstep plant keeps within its slack of it).
REPORT_PERIOD_NS = 2 * NS


def is_parameter_change(cdr: bytes) -> bool:
    """A ``/parameter_events`` message that changes or deletes a parameter (a ``ros2 param set``).

    A node's declarations at its start (``new_parameters`` only) are not changes, and whether the
    recorder hears them depends on how soon its reader matched: logged, they would make two runs
    with one seed differ. Bytes that do not parse are logged (they are evidence).
    """
    from rcl_interfaces.msg import ParameterEvent
    from rclpy.serialization import deserialize_message

    try:
        event = deserialize_message(cdr, ParameterEvent)
    except Exception:  # noqa: BLE001 - any failure of the C deserialiser: keep the bytes
        return True
    return bool(event.changed_parameters or event.deleted_parameters)


def stamp_and_frame(cdr: bytes) -> tuple[int, int, bytes]:
    """``(sec, nanosec, frame_id bytes)`` at the start of a little-endian CDR payload with a header.

    Robust to any bytes: too short a payload gives ``(-1, 0, b"")``.
    """
    if len(cdr) < 16 or cdr[1] != 1:
        return -1, 0, b""
    sec, nanosec = _TIME.unpack_from(cdr, 4)
    (n,) = struct.unpack_from("<I", cdr, 12)
    return sec, nanosec, bytes(cdr[16:16 + max(0, n - 1)]) if 0 < n <= 256 else b""


class LogTimes:
    """The recorder's log-time rules, ROS-free: messages in (CDR bytes), ``(topic, bytes, log time)`` to write out.

    See the module docstring for the rules.

    Parameters
    ----------
    writer : callable
        ``writer(topic, cdr, log_time_ns)``: where the messages go (a :class:`BagWriter`'s ``write``).
    graph_id : str
        The graph whose stamps are log times.
    """

    def __init__(self, writer, graph_id: str = ""):
        self.write = writer
        self.frame = T.graph_frame(graph_id).encode()
        self.clock_ns = 0
        self._previous_ns = 0  # the graph's state before the latest one
        self._setpoint: Optional[tuple[float, int]] = None  # the latest course setpoint [deg] and its log time
        self.timeline = Timeline()  # the graph's time goes forward; a new timeline (a restarted plant) after 3 states
        self._stepped = False  # a state of the graph has been logged at clock_ns
        self._ahead: dict[int, bytes] = {}  # /clock messages ahead of the graph's time, by stamp
        self._early: list = []  # messages before the graph's first state (a restarted recorder): logged once its time is known
        self.refused_times = 0  # messages logged at the graph's time instead of their own stamp

    def _hold(self, handler, *args) -> bool:
        """Before the first state of the graph the time is not known: keep the message for later (bounded)."""
        if self._stepped or len(self._early) >= MAX_EARLY:
            return False
        self._early.append((handler, args))
        return True

    def _own_stamp(self, cdr: bytes) -> int | None:
        sec, nanosec, frame = stamp_and_frame(cdr)
        if frame != self.frame or sec < 0 or not 0 <= nanosec < NS:
            return None
        return sec * NS + nanosec

    def state(self, cdr: bytes) -> None:
        ns = self._own_stamp(cdr)
        if ns is None or not self.timeline.check(ns).accepted:  # not the graph's, or an outlier (a forged stamp)
            if not self._hold(self._refused_state, cdr):
                self._refused_state(cdr)
            return
        for stamp in sorted(t for t in self._ahead if t < ns):  # never matched by a state: not the plant's
            self._foreign_clock(self._ahead.pop(stamp))
        self._ahead.pop(ns, None)  # the plant's /clock of this step, which came first
        self._previous_ns, self.clock_ns = self.clock_ns, ns
        first = not self._stepped
        self._stepped = True
        if first:  # what came before the graph's first state is logged at its time, before it (the officer's first order)
            self._replay_early()
        self.write(T.STATE.name, cdr, ns)
        self.write(T.CLOCK.name, encode_clock(ns), ns)  # the plant's /clock of this step (see the module docstring)

    def _refused_state(self, cdr: bytes) -> None:
        self.refused_times += 1
        self.write(T.STATE.name, cdr, self.clock_ns)

    def _replay_early(self) -> None:
        early, self._early = self._early, []
        for handler, args in early:
            handler(*args)

    def stamped(self, topic: str, cdr: bytes) -> None:
        if self._hold(self.stamped, topic, cdr):
            return
        ns = self._own_stamp(cdr)
        if ns is None or not self.clock_ns - MAX_LAG_NS <= ns <= self.clock_ns + MAX_LEAD_NS:
            self.refused_times += 1
            ns = self.clock_ns
        self.write(topic, cdr, ns)

    def unstamped(self, topic: str, cdr: bytes) -> None:
        if self._hold(self.unstamped, topic, cdr):
            return
        self.write(topic, cdr, self.clock_ns)

    def setpoint(self, cdr: bytes) -> None:
        """A ``/bridge/course_setpoint``: logged at the graph's time, and remembered for its announcement."""
        if self._hold(self.setpoint, cdr):
            return
        self.write(T.COURSE_SETPOINT.name, cdr, self.clock_ns)
        try:
            self._setpoint = (decode_float64(cdr), self.clock_ns)
        except CdrError:
            self._setpoint = None

    def announcement(self, cdr: bytes) -> None:
        """An ``/autopilot/set_course``: at the log time of the setpoint it answers, if that came one state ago.

        In lockstep the plant publishes a setpoint, waits for the autopilot's announcement, then the
        next state; on a busy host that state can reach the recorder before the announcement does
        (two publishers, no order between them). The announcement belongs to the setpoint's step.
        """
        if self._hold(self.announcement, cdr):
            return
        ns = self.clock_ns
        try:
            course = decode_float64(cdr)
        except CdrError:
            course = math.nan
        if (self._setpoint is not None and self._setpoint[1] == self._previous_ns < self.clock_ns
                and same_angle(math.radians(course), math.radians(self._setpoint[0]))):
            ns = self._previous_ns
        self.write(T.SET_COURSE.name, cdr, ns)

    def clock(self, cdr: bytes) -> None:
        """A /clock from the domain: the plant's is logged already (from its state); anything else is logged as received."""
        if self._hold(self.clock, cdr):
            return
        stamp = None
        if len(cdr) == 12 and cdr[1] == 1:
            sec, nanosec = _TIME.unpack_from(cdr, 4)
            if sec >= 0 and nanosec < NS and bytes(cdr) == encode_clock(sec * NS + nanosec):
                stamp = sec * NS + nanosec
        if stamp is not None:
            if self._stepped and stamp == self.clock_ns:
                return  # the plant's, after its state
            if self.clock_ns < stamp <= self.clock_ns + MAX_LEAD_NS and stamp not in self._ahead:
                self._ahead[stamp] = bytes(cdr)  # the plant's before its state, or someone's: decided when the state comes
                return
        self._foreign_clock(cdr)

    def _foreign_clock(self, cdr: bytes) -> None:
        self.refused_times += 1
        self.write(T.CLOCK.name, cdr, self.clock_ns)

    def flush(self) -> None:
        """At the end: messages still waiting for the graph's time are logged at the last one known; /clock
        messages still waiting for their state were not the plant's."""
        self._stepped = True
        self._replay_early()
        for stamp in sorted(self._ahead):
            self._foreign_clock(self._ahead.pop(stamp))


class OrderRelay:
    """The recorder's one duty besides recording: pass on an order that only it may have heard.

    ``ros2 topic pub --once`` publishes as soon as one reader has matched, and a volatile message
    never reaches a reader that matched later: often the recorder alone hears a one-shot order
    (measured here: 20 of 21 orders reached the recorder, 5 of 20 the autopilot). The recorder
    reads ``/autopilot/set_course`` too; a valid order that the autopilot has not announced within
    ``wait`` wall seconds is published again, once, on the recorder's own long-matched writer, if
    no other order came within ``wait`` before it (a lone order, not a stream). The graph's own
    orders (the scenario's officer, the console's re-sends) are acknowledged at once and never
    relayed, so a lockstep log stays the same from run to run. Times: wall seconds.
    """

    def __init__(self, wait: float = 0.3):
        self.wait = wait
        self.announced: Optional[float] = None  # the course the autopilot last announced [rad]
        self.pending: Optional[tuple[float, float]] = None  # (course [rad], heard at)
        self.relayed: Optional[float] = None
        self.count = 0
        self._last_heard: Optional[float] = None  # when the latest order other than this relay's own came

    def heard(self, now: float, course: float) -> None:
        """A valid order [rad] on /bridge/course_setpoint (the user's, the graph's, or this relay's own)."""
        if same_angle(course, self.relayed):
            return  # this relay's own copy coming back
        previous, self._last_heard = self._last_heard, now
        if same_angle(course, self.announced) or (previous is not None and now - previous < self.wait):
            # The course in force already; or orders in a stream (a fuzz, the console's re-sends, a backlog this
            # recorder works through late): the relay is for a lone one-shot order. Relayed from a stream, an order
            # the recorder took late can arrive after a newer one and undo it (the plant's console keeps the newest).
            self.pending = None
            return
        self.pending = (course, now)

    def announce(self, course: float) -> None:
        """The autopilot announced the course it steers [rad]."""
        self.announced = course
        self.relayed = None
        if self.pending is not None and same_angle(self.pending[0], course):
            self.pending = None

    def due(self, now: float) -> Optional[float]:
        """The course to relay now [rad], or None."""
        if self.pending is None or now - self.pending[1] < self.wait:
            return None
        course, self.pending, self.relayed = self.pending[0], None, self.pending[0]
        self.count += 1
        return course


class RecorderNode:
    """Subscribes raw to ``topics`` and writes them with a :class:`BagWriter` at the :class:`LogTimes`.

    Parameters
    ----------
    writer : BagWriter
    topics : sequence of Topic
    times : LogTimes
        The log-time rules (writing to ``writer``).
    stats_path : Path, optional
        Where its stats go, every 2 s and at exit.
    context : rclpy.Context, optional
    """

    def __init__(self, writer: BagWriter, topics: Sequence[T.Topic], times: LogTimes, stats_path: Optional[Path] = None, context=None):
        from rclpy.node import Node

        self.writer = writer
        self.times = times
        self.stats_path = stats_path
        self.node = Node(T.RECORDER, context=context)
        self.node.add_on_set_parameters_callback(rosenv.parameter_guard())  # log times are its own: no sim time
        self.cpu = rosenv.CpuMeter()
        self.oversized = 0
        self.relay = OrderRelay()
        self.pub_relay = rosenv.publisher(self.node, T.COURSE_SETPOINT)
        self.pub_logged = rosenv.publisher(self.node, T.LOGGED)
        self._reported_ns: Optional[int] = None  # the state stamp last reported on /recorder/logged
        self._relay_timer = self.node.create_timer(0.05, self._relay_due)
        self._tick_timer = self.node.create_timer(0.25, writer.tick)  # unfinished chunks and metadata of a quiet log
        self._progress_timer = self.node.create_timer(0.25, self._report)  # the last states' progress too (a plant at its end waits)
        if stats_path is not None:  # kept current, so a recorder killed by SIGKILL still tells what it did
            self._stats_timer = self.node.create_timer(2.0, lambda: stats_path.write_text(json.dumps(self.stats(), indent=2)))
        for topic in topics:
            if topic is T.STATE:
                handler = self._state
            elif topic is T.CLOCK:
                handler = self.times.clock
            elif topic is T.COURSE_SETPOINT:
                handler = self.times.setpoint
            elif topic is T.SET_COURSE:
                handler = self.times.announcement
            elif topic is T.PARAMETER_EVENTS:
                handler = self._parameter_event
            elif topic.type_name in HEADER_FIRST:
                handler = lambda cdr, t=topic.name: self.times.stamped(t, cdr)  # noqa: E731
            else:
                handler = lambda cdr, t=topic.name: self.times.unstamped(t, cdr)  # noqa: E731
            if topic is T.COURSE_SETPOINT:
                handler = self._with_relay(handler)
            elif topic is T.SET_COURSE:
                handler = self._with_announcement(handler)
            self.node.create_subscription(topic.msg_class, topic.name, self._metered(handler), topic.qos.recorder(), raw=True)

    def _metered(self, handler):
        def on_message(cdr: bytes) -> None:
            self.cpu.tick()
            if len(cdr) > RECORD_MAX_BYTES:
                self.oversized += 1  # a log is evidence, not a disk-filling device: counted, not written
                return
            handler(cdr)

        return on_message

    def _state(self, cdr: bytes) -> None:
        """A state written (or refused) by the log-time rules; every :data:`REPORT_PERIOD_NS` of the graph's time, the progress."""
        self.times.state(cdr)
        if self._reported_ns is None or self.times.clock_ns - self._reported_ns >= REPORT_PERIOD_NS:
            self._report()

    def _report(self) -> None:
        """Publish the progress on /recorder/logged if it moved since the last report."""
        ns = self.times.clock_ns
        if ns != self._reported_ns:
            self._reported_ns = ns
            self.pub_logged.publish(convert.header(ns, self.times.frame.decode()))

    def _parameter_event(self, cdr: bytes) -> None:
        if is_parameter_change(cdr):
            self.times.unstamped(T.PARAMETER_EVENTS.name, cdr)

    def _with_relay(self, handler):
        def on_setpoint(cdr: bytes) -> None:
            handler(cdr)
            try:
                self.relay.heard(time.monotonic(), convert.course_from_degrees(convert.parse_float64(cdr)))
            except convert.InvalidMessage:
                pass

        return on_setpoint

    def _with_announcement(self, handler):
        def on_set_course(cdr: bytes) -> None:
            handler(cdr)
            try:
                self.relay.announce(convert.course_from_degrees(convert.parse_float64(cdr)))
            except convert.InvalidMessage:
                pass

        return on_set_course

    def _relay_due(self) -> None:
        course = self.relay.due(time.monotonic())
        if course is not None:
            self.pub_relay.publish(convert.course_setpoint(math.degrees(course)))

    def handled(self) -> int:
        """Messages taken so far (what its exit waits on: see ``rosenv.spin``)."""
        return self.cpu.count

    def stats(self) -> dict:
        """What the recorder wrote, for bringup's summary."""
        return {"messages": self.writer.counts, "refused_times": self.times.refused_times, "oversized_not_recorded": self.oversized,
                "orders_relayed": self.relay.count, "cpu": self.cpu.summary()}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m ship_bridge.recorder --out logs/RUN``."""
    parser = argparse.ArgumentParser(prog="ship_bridge.recorder", description="Record the contract's topics to MCAP.")
    parser.add_argument("--out", type=Path, required=True, help="log directory to create (must not exist)")
    parser.add_argument("--run", type=Path, help="run file (the graph's identity)")
    parser.add_argument("--chunk-kib", type=int, default=256, help="MCAP chunk size in KiB (default 256)")
    parser.add_argument("--file-index", type=int, default=0, help="index of the .mcap file in the bag (a restarted recorder's is the next)")
    parser.add_argument("--stats", type=Path, help="write what the recorder wrote as JSON here at exit")
    args, ros_args = parser.parse_known_args(argv)

    rosenv.configure()
    graph_id = ""
    if args.run:
        from ship_sim.scenario import load_run

        graph_id = load_run(args.run).graph_id
    writer = BagWriter(args.out, T.RECORDED, chunk_size=args.chunk_kib * 1024, index=args.file_index)
    times = LogTimes(writer.write, graph_id)
    try:
        rosenv.run_node(lambda: RecorderNode(writer, T.RECORDED, times, args.stats), ros_args, stats=args.stats, drain_attr="handled")
    finally:
        times.flush()
        writer.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
