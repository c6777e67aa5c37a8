"""The recorder node: every topic of the contract, as received (CDR bytes), into a rosbag2-style MCAP log.

Passive, as rosbag2's recorder: it publishes nothing and nobody waits for it. The per-step writers
keep every sample it has not acknowledged (:class:`ship_msgs.topic.Qos`), so a recorder that the
host holds back falls behind and catches up, and loses nothing.

Log times are sim time, read from the bytes without deserialising. A message on one of the
graph's signed links (:data:`ship_msgs.topics.SIGNED`) that carries the run's tag is the graph's
own: it is logged on its channel at its own stamp, however far from the latest state (a controller
held back answers an old state; a recorder behind on states reads commands ahead of them), with the
tag taken off (the log repeats to the bit from run to run, and holds no tag), and its states give
the graph's time. A message on a
signed link without the tag (a copy, a forgery, another graph's), or an own message stamped before
the last one of its topic (a replay), is evidence: logged as received on ``/refused<topic>`` at the
graph's time, so no forged stamp moves the log's time or reorders it. Other stamped messages of the
graph's frame (odometry, diagnostics) are logged at their stamp when it lies near the graph's time,
the rest at the graph's time. ``/clock`` is not read: the recorder writes the plant's clock itself,
right after each state of the graph at its stamp (the plant publishes ``/clock`` on DDS only while
someone else listens). SIGINT/SIGTERM finish the file and write ``metadata.yaml``; a SIGKILL leaves
every finished chunk readable.
"""

from __future__ import annotations

import argparse
import json
import sys
from contextlib import ExitStack
from pathlib import Path
from typing import Optional, Sequence

from ship_base.stamps import Timeline
from ship_base.units import NS
from ship_bridge.bag import BagWriter
from ship_msgs import convert, rosenv
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey
from ship_msgs.cdr import encode_clock, stamp_of
from ship_runtime.cpu import CpuMeter
from ship_runtime.process import node_main

#: Types whose CDR payload starts with a ``std_msgs/Header`` (stamp, frame_id).
HEADER_FIRST = {"sensor_msgs/msg/JointState", "diagnostic_msgs/msg/DiagnosticArray", "nav_msgs/msg/Odometry", "sensor_msgs/msg/Imu",
                "sensor_msgs/msg/NavSatFix", "geometry_msgs/msg/TwistWithCovarianceStamped"}
#: Messages held until the graph's first state gives the recorder its time (a restarted recorder's first moments).
MAX_EARLY = 10_000
#: Largest message the recorder writes [bytes]; larger ones (far beyond the contract) are counted in its stats.
RECORD_MAX_BYTES = 1 << 20
#: Largest lag of a stamped message of the graph behind the latest state [ns] (a late answer, not a stale stamp).
MAX_LAG_NS = 60 * NS
#: Largest lead of a stamped message of the graph over the latest state [ns] (a command answers a state; an order precedes it).
MAX_LEAD_NS = NS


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


class LogTimes:
    """The recorder's log-time rules, ROS-free: messages in (CDR bytes), ``(topic, bytes, log time)`` to write out.

    See the module docstring for the rules.

    Parameters
    ----------
    writer : callable
        ``writer(topic, cdr, log_time_ns)``: where the messages go (a :class:`BagWriter`'s ``write``).
    key : LinkKey
        The run's key: what carries its tag is the graph's own.
    graph_id : str
        The graph whose frame the unsigned stamped messages name.
    """

    def __init__(self, writer, key: LinkKey, graph_id: str = ""):
        self.write = writer
        self.key = key
        self.frame = T.graph_frame(graph_id)
        self.clock_ns = 0
        self.timeline = Timeline(back=False)  # the graph's time goes forward; an older signed state is a replay
        self._last: dict[str, int] = {}  # the latest stamp logged per signed topic
        self._stepped = False  # a state of the graph has been logged at clock_ns
        self._early: list = []  # messages before the graph's first state (a restarted recorder): logged once its time is known
        self.refused = 0  # messages on signed links kept as evidence
        self.refused_times = 0  # unsigned messages logged at the graph's time instead of their own stamp

    def _hold(self, handler, *args) -> bool:
        """Before the first state of the graph the time is not known: keep the message for later (bounded)."""
        if self._stepped or len(self._early) >= MAX_EARLY:
            return False
        self._early.append((handler, args))
        return True

    def _own(self, topic: str, cdr: bytes) -> Optional[tuple[int, bytes]]:
        """``(stamp, bytes without the tag)`` of a signed message of the graph's own, not a replay; None otherwise."""
        plain = convert.untag(topic, cdr, self.key)
        if plain is None:
            return None
        ns, _ = stamp_of(plain)
        if ns is None or (topic != T.DIAGNOSTICS.name and ns < self._last.get(topic, -1)):  # /diagnostics: every node writes
            return None
        return ns, plain

    def _evidence(self, topic: str, cdr: bytes) -> None:
        self.refused += 1
        self.write(T.REFUSED_PREFIX + topic, cdr, self.clock_ns)

    def state(self, cdr: bytes) -> None:
        own = self._own(T.STATE.name, cdr)
        if own is None or not self.timeline.check(own[0]).accepted:
            if not self._hold(self._evidence, T.STATE.name, cdr):
                self._evidence(T.STATE.name, cdr)
            return
        ns, plain = own
        self._last[T.STATE.name] = self.clock_ns = ns
        first = not self._stepped
        self._stepped = True
        if first:  # what came before the graph's first state is logged at its time, before it (the officer's first order)
            self._replay_early()
        self.write(T.STATE.name, plain, ns)
        self.write(T.CLOCK.name, encode_clock(ns), ns)  # the plant's /clock of this step (see the module docstring)

    def _replay_early(self) -> None:
        early, self._early = self._early, []
        for handler, args in early:
            handler(*args)

    def signed(self, topic: str, cdr: bytes) -> None:
        """A message on a signed link other than the state (commands, the console's order, the autopilot's announcement)."""
        if self._hold(self.signed, topic, cdr):
            return
        own = self._own(topic, cdr)
        # no window about the graph's time: the tag makes the stamp the graph's own, and a loaded host reorders topics
        # (a lagging controller answers a state long past; a recorder behind on states takes commands 40 s ahead of them,
        # which a 1 s lead bound sent to the evidence); only a replay (:meth:`_own`) is evidence
        if own is None:
            self._evidence(topic, cdr)
            return
        ns, plain = own
        self._last[topic] = ns
        self.write(topic, plain, ns)

    def stamped(self, topic: str, cdr: bytes) -> None:
        if self._hold(self.stamped, topic, cdr):
            return
        ns, frame = stamp_of(cdr)
        if ns is None or frame != self.frame or not self.clock_ns - MAX_LAG_NS <= ns <= self.clock_ns + MAX_LEAD_NS:
            self.refused_times += 1
            ns = self.clock_ns
        self.write(topic, cdr, ns)

    def unstamped(self, topic: str, cdr: bytes) -> None:
        if self._hold(self.unstamped, topic, cdr):
            return
        self.write(topic, cdr, self.clock_ns)

    def flush(self) -> None:
        """At the end: messages still waiting for the graph's time are logged at the last one known."""
        self._stepped = True
        self._replay_early()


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
        self.cpu = CpuMeter()
        self.oversized = 0
        self._tick_timer = self.node.create_timer(0.25, writer.tick)  # unfinished chunks and metadata of a quiet log
        if stats_path is not None:  # kept current, so a recorder killed by SIGKILL still tells what it did
            self._stats_timer = self.node.create_timer(2.0, lambda: stats_path.write_text(json.dumps(self.stats(), indent=2)))
        for topic in topics:
            if topic is T.CLOCK:
                continue  # written from the graph's states (see the module docstring)
            if topic is T.STATE:
                handler = self.times.state
            elif topic.signed:
                handler = lambda cdr, t=topic.name: self.times.signed(t, cdr)  # noqa: E731
            elif topic is T.PARAMETER_EVENTS:
                handler = self._parameter_event
            elif topic.type_name in HEADER_FIRST:
                handler = lambda cdr, t=topic.name: self.times.stamped(t, cdr)  # noqa: E731
            else:
                handler = lambda cdr, t=topic.name: self.times.unstamped(t, cdr)  # noqa: E731
            self.node.create_subscription(topic.msg_class, topic.name, self._metered(handler), topic.qos.recorder(), raw=True)

    def _metered(self, handler):
        def on_message(cdr: bytes) -> None:
            self.cpu.tick()
            if len(cdr) > RECORD_MAX_BYTES:
                self.oversized += 1  # a log is evidence, not a disk-filling device: counted, not written
                return
            handler(cdr)

        return on_message

    def _parameter_event(self, cdr: bytes) -> None:
        if is_parameter_change(cdr):
            self.times.unstamped(T.PARAMETER_EVENTS.name, cdr)

    def handled(self) -> int:
        """Messages taken so far (what its exit waits on: see :func:`ship_runtime.process.spin`)."""
        return self.cpu.count

    def stats(self) -> dict:
        """What the recorder wrote, for bringup's summary."""
        return {"messages": self.writer.counts, "refused": self.times.refused, "refused_times": self.times.refused_times,
                "oversized_not_recorded": self.oversized, "cpu": self.cpu.summary()}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m ship_bridge.recorder --out logs/RUN``."""
    parser = argparse.ArgumentParser(prog="ship_bridge.recorder", description="Record the contract's topics to MCAP.")
    parser.add_argument("--out", type=Path, required=True, help="log directory to create (must not exist)")
    parser.add_argument("--run", type=Path, help="run file (the graph's identity)")
    parser.add_argument("--chunk-kib", type=int, default=256, help="MCAP chunk size in KiB (default 256)")
    parser.add_argument("--file-index", type=int, default=0, help="index of the .mcap file in the bag (a restarted recorder's is the next)")
    parser.add_argument("--stats", type=Path, help="write what the recorder wrote as JSON here at exit")
    args, ros_args = parser.parse_known_args(argv)

    with ExitStack() as closing:  # the log is finished however the node ends, the early messages flushed into it first

        def prepare(key: LinkKey):
            graph_id = ""
            if args.run:
                from ship_sim.scenario import load_run

                graph_id = load_run(args.run).graph_id
            writer = BagWriter(args.out, T.LOG_CHANNELS, chunk_size=args.chunk_kib * 1024, index=args.file_index)
            closing.callback(writer.close)
            times = LogTimes(writer.write, key, graph_id)
            closing.callback(times.flush)
            return lambda: RecorderNode(writer, T.RECORDED, times, args.stats)

        return node_main(T.RECORDER, prepare, ros_args, stats=args.stats, drain_attr="handled")

if __name__ == "__main__":
    sys.exit(main())
