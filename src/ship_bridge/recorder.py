"""The recorder node: every topic of the contract, as received (CDR bytes), into a rosbag2-style MCAP log.

Log times are sim time, read from the bytes without deserialising: a stamped message of this graph
(its ``frame_id`` names the graph, its stamp a valid sim time) is logged at its own stamp; every
other message (unstamped, another graph's, a stamp that is negative or ahead of the graph's time)
at the graph's current sim time, the stamp of its latest ``/ship/state``. The log therefore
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
import struct
import sys
from pathlib import Path
from typing import Sequence

from ship_base.units import NS
from ship_bridge.bag import BagWriter
from ship_msgs import rosenv
from ship_msgs.cdr import encode_clock
from ship_msgs import topics as T

#: Types whose CDR payload starts with a ``std_msgs/Header`` (stamp, frame_id).
HEADER_FIRST = {"sensor_msgs/msg/JointState", "diagnostic_msgs/msg/DiagnosticArray"}
_TIME = struct.Struct("<iI")
#: Largest lead of a stamped message of the graph over the latest state [ns] (a command answers a state).
MAX_LEAD_NS = NS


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
        self._stepped = False  # a state of the graph has been logged at clock_ns
        self._ahead: dict[int, bytes] = {}  # /clock messages ahead of the graph's time, by stamp
        self.refused_times = 0  # messages logged at the graph's time instead of their own stamp

    def _own_stamp(self, cdr: bytes) -> int | None:
        sec, nanosec, frame = stamp_and_frame(cdr)
        if frame != self.frame or sec < 0 or not 0 <= nanosec < NS:
            return None
        return sec * NS + nanosec

    def state(self, cdr: bytes) -> None:
        ns = self._own_stamp(cdr)
        if ns is None or ns < self.clock_ns or (ns == self.clock_ns and self._stepped):
            self.refused_times += 1
            self.write(T.STATE.name, cdr, self.clock_ns)
            return
        for stamp in sorted(t for t in self._ahead if t < ns):  # never matched by a state: not the plant's
            self._foreign_clock(self._ahead.pop(stamp))
        self._ahead.pop(ns, None)  # the plant's /clock of this step, which came first
        self.clock_ns = ns
        self._stepped = True
        self.write(T.STATE.name, cdr, ns)
        self.write(T.CLOCK.name, encode_clock(ns), ns)  # the plant's /clock of this step (see the module docstring)

    def stamped(self, topic: str, cdr: bytes) -> None:
        ns = self._own_stamp(cdr)
        if ns is None or ns > self.clock_ns + MAX_LEAD_NS:
            self.refused_times += 1
            ns = self.clock_ns
        self.write(topic, cdr, ns)

    def unstamped(self, topic: str, cdr: bytes) -> None:
        self.write(topic, cdr, self.clock_ns)

    def clock(self, cdr: bytes) -> None:
        """A /clock from the domain: the plant's is logged already (from its state); anything else is logged as received."""
        stamp = None
        if len(cdr) == 12 and cdr[1] == 1:
            sec, nanosec = _TIME.unpack_from(cdr, 4)
            if sec >= 0 and nanosec < NS and bytes(cdr) == encode_clock(sec * NS + nanosec):
                stamp = sec * NS + nanosec
        if stamp is not None:
            if self._stepped and stamp == self.clock_ns:
                return  # the plant's, after its state
            ahead = stamp > self.clock_ns or (stamp == self.clock_ns and not self._stepped)
            if ahead and stamp <= self.clock_ns + MAX_LEAD_NS and stamp not in self._ahead:
                self._ahead[stamp] = bytes(cdr)  # the plant's before its state, or someone's: decided when the state comes
                return
        self._foreign_clock(cdr)

    def _foreign_clock(self, cdr: bytes) -> None:
        self.refused_times += 1
        self.write(T.CLOCK.name, cdr, self.clock_ns)

    def flush(self) -> None:
        """At the end: /clock messages still waiting for a state were not the plant's."""
        for stamp in sorted(self._ahead):
            self._foreign_clock(self._ahead.pop(stamp))


class RecorderNode:
    """Subscribes raw to ``topics`` and writes them with a :class:`BagWriter` at the :class:`LogTimes`.

    Parameters
    ----------
    writer : BagWriter
    topics : sequence of Topic
    times : LogTimes
        The log-time rules (writing to ``writer``).
    context : rclpy.Context, optional
    """

    def __init__(self, writer: BagWriter, topics: Sequence[T.Topic], times: LogTimes, context=None):
        from rclpy.node import Node

        self.writer = writer
        self.times = times
        self.node = Node(T.RECORDER, context=context)
        self.cpu = rosenv.CpuMeter()
        for topic in topics:
            if topic is T.STATE:
                handler = self.times.state
            elif topic is T.CLOCK:
                handler = self.times.clock
            elif topic.type_name in HEADER_FIRST:
                handler = lambda cdr, t=topic.name: self.times.stamped(t, cdr)  # noqa: E731
            else:
                handler = lambda cdr, t=topic.name: self.times.unstamped(t, cdr)  # noqa: E731
            self.node.create_subscription(topic.msg_class, topic.name, self._metered(handler), topic.qos.recorder(), raw=True)

    def _metered(self, handler):
        def on_message(cdr: bytes) -> None:
            self.cpu.tick()
            handler(cdr)

        return on_message

    def stats(self) -> dict:
        """What the recorder wrote, for bringup's summary."""
        return {"messages": self.writer.counts, "refused_times": self.times.refused_times, "cpu": self.cpu.summary()}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m ship_bridge.recorder --out logs/RUN``."""
    parser = argparse.ArgumentParser(prog="ship_bridge.recorder", description="Record the contract's topics to MCAP.")
    parser.add_argument("--out", type=Path, required=True, help="log directory to create (must not exist)")
    parser.add_argument("--run", type=Path, help="run file (the graph's identity)")
    parser.add_argument("--chunk-kib", type=int, default=256, help="MCAP chunk size in KiB (default 256)")
    parser.add_argument("--stats", type=Path, help="write what the recorder wrote as JSON here at exit")
    args, ros_args = parser.parse_known_args(argv)

    rosenv.configure()
    graph_id = ""
    if args.run:
        from ship_sim.scenario import load_run

        graph_id = load_run(args.run).graph_id
    writer = BagWriter(args.out, T.TOPICS, chunk_size=args.chunk_kib * 1024)
    times = LogTimes(writer.write, graph_id)
    try:
        rosenv.run_node(lambda: RecorderNode(writer, T.TOPICS, times), ros_args, stats=args.stats)
    finally:
        times.flush()
        writer.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
