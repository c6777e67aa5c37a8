"""Replay a log like ``ros2 bag play``: its messages as recorded (raw CDR bytes), with its ``/clock``.

Two pacings:

- **timed** (``rate`` sim seconds per wall second, ``inf`` = as fast as the graph takes them): the
  messages go out at their log times, scaled; ``loop`` starts over at the end.
- **lockstep** (one or more :class:`Handshake`): after each message on a stimulus topic the replay
  waits for the controller's answer (matched by stamp, or the next message) before going on, as the
  plant does in a scenario run. This is how the tests feed recorded sensor topics to a fresh
  controller and compare its answers with the recorded ones byte for byte; a new controller is one
  more handshake (e.g. ``Handshake(STATE, STABILIZER_COMMAND)``).

Messages are published as the bytes stored in the log (rclpy publishes ``bytes`` with
``publish_raw``): nothing is re-serialised, so what a subscriber receives is what the recorder
received. Within one log time the file (arrival) order is kept, which in lockstep logs is the
causal order: a setpoint before the state it applies to.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any, Optional, Sequence

from ship_base.units import NS
from ship_bridge.bag import LogError, LogInfo, RawMessage, read_raw, scan_log
from ship_bridge.log_check import check_metadata
from ship_msgs import convert
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey
from ship_msgs.cdr import stamp_of
from ship_msgs.topics import TypeNotInstalled, message_class

#: The names of the contract's signed JointState topics (:data:`ship_msgs.topics.SIGNED`), which a replay signs again.
SIGNED = frozenset(t.name for t in T.SIGNED if t.type_name == "sensor_msgs/msg/JointState")

CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"


class Match(Enum):
    """How an answer is matched to the stimulus it answers."""

    STAMP = "stamp"  # the answer's header stamp equals the stimulus's (JointState commands)
    NEXT = "next"  # the next message on the answer topic (e.g. set_course acknowledging a setpoint)


@dataclass(frozen=True)
class Handshake:
    """In lockstep replay: after publishing on ``stimulus``, wait for a message on ``answer``."""

    stimulus: str
    answer: str
    match: Match = Match.STAMP


@dataclass(frozen=True)
class ReplayOptions:
    """What to replay and how.

    Attributes
    ----------
    topics : tuple of str or None
        Topics to publish (None: every topic of the log). ``/clock`` is added when ``clock``.
    rate : float
        Sim seconds per wall second in timed replay (``math.inf``: no waiting). Ignored between
        handshake steps, which go as fast as the answers come.
    loop : bool
        Start over at the end (timed replay) until interrupted.
    clock : bool
        Publish the log's ``/clock`` (or, if it has none, a ``/clock`` before each new log time).
    handshakes : tuple of Handshake
        Lockstep answers to wait for.
    answer_timeout : float
        Wall seconds to wait for an answer before counting a timeout and going on.
    connect_timeout : float
        Wall seconds to wait for the subscribers/publishers the replay needs.
    allow_truncated : bool
        Replay the readable part of a truncated log instead of refusing it.
    delay : float
        Wall seconds to wait after connecting before the first message (discovery of late
        subscribers, like ``ros2 bag play --delay``).
    wait_subscribers : int
        Subscribers every publisher must have before the replay starts (0: do not wait).
    key : LinkKey, optional
        Sign the messages of the contract's signed topics with this key (the log keeps them without
        their tag), so the graph's nodes built with the same key take them; their answers are kept
        with the tag taken off, as the log keeps them.
    """

    topics: Optional[tuple[str, ...]] = None
    rate: float = 1.0
    loop: bool = False
    clock: bool = True
    handshakes: tuple[Handshake, ...] = ()
    answer_timeout: float = 5.0
    connect_timeout: float = 10.0
    allow_truncated: bool = False
    delay: float = 0.0
    wait_subscribers: int = 0
    key: Optional[LinkKey] = None

    def __post_init__(self) -> None:
        if not (self.rate > 0):
            raise ValueError(f"rate: expected a positive number of sim seconds per wall second (or inf), found {self.rate}")
        if self.loop and self.handshakes:
            raise ValueError("loop: a lockstep replay (handshakes) cannot loop: time would run backwards for the controller")


@dataclass
class ReplayResult:
    """What a replay did."""

    published: int = 0
    loops: int = 0
    answers: dict[str, list[RawMessage]] = field(default_factory=dict)
    timeouts: dict[str, int] = field(default_factory=dict)
    wall_time_s: float = 0.0


def _qos_from_rosbag2(profiles: list[dict[str, Any]], fallback: Any) -> Any:
    """An rclpy QoSProfile from the first rosbag2 v9 profile of a channel (history, depth, reliability, durability)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    if not profiles:
        return fallback
    p = profiles[0]
    try:
        return QoSProfile(
            history=HistoryPolicy[str(p["history"]).upper()],
            depth=max(1, int(p.get("depth", 10))),
            reliability=ReliabilityPolicy[str(p["reliability"]).upper()],
            durability=DurabilityPolicy[str(p["durability"]).upper()],
        )
    except (KeyError, ValueError):
        return fallback


def open_for_replay(log: str | Path, options: ReplayOptions) -> tuple[LogInfo, frozenset[str]]:
    """Validate a log and pick the topics to replay (the messages are streamed when replayed).

    Raises
    ------
    LogError
        Missing, empty, truncated (unless allowed), non-ros2 or corrupt MCAP; a ``metadata.yaml`` that
        disagrees with its MCAP; a requested topic the log lacks; a type that is not installed.
    """
    contents = scan_log(log, allow_truncated=options.allow_truncated)
    if Path(log).is_dir() and (Path(log) / "metadata.yaml").is_file():
        check_metadata(log, contents)
    counts = contents.counts
    wanted = set(options.topics) if options.topics is not None else set(contents.channels)
    missing = sorted(wanted - set(contents.channels))
    if missing:
        raise LogError(f"{contents.path}: no topic(s) {missing} in the log; it has {sorted(contents.channels)}")
    for h in options.handshakes:
        if h.stimulus not in wanted:
            raise LogError(f"handshake stimulus {h.stimulus} is not among the replayed topics {sorted(wanted)}")
    if options.clock and CLOCK_TOPIC in contents.channels:
        wanted.add(CLOCK_TOPIC)
    for topic in sorted(wanted):
        try:
            message_class(contents.channels[topic].type_name, topic)
        except TypeNotInstalled as exc:
            raise LogError(str(exc)) from None
    if not any(counts.get(t, 0) for t in wanted):
        raise LogError(f"{contents.path}: no messages on {sorted(wanted)} (counts {counts})")
    return contents, frozenset(wanted)


class Replayer:
    """Publishes a log's messages on a node of its own.

    Parameters
    ----------
    log : str or Path
        Log directory or ``.mcap``.
    options : ReplayOptions
    context : rclpy.Context, optional
    node_name : str
    """

    def __init__(self, log: str | Path, options: ReplayOptions = ReplayOptions(), context=None, node_name: str = "replay"):
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.options = options
        self.path = log
        self.log, self.topics = open_for_replay(log, options)
        self.count = sum(self.log.counts.get(t, 0) for t in self.topics)
        self.node = Node(node_name, context=context)
        self.context = context
        default = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.publishers = {}
        for topic in sorted(t for t in self.topics if self.log.counts.get(t, 0)):
            ch = self.log.channels[topic]
            qos = _qos_from_rosbag2(ch.offered_qos_profiles, default)
            self.publishers[topic] = self.node.create_publisher(message_class(ch.type_name, topic), topic, qos)
        self.synth_clock = options.clock and CLOCK_TOPIC not in self.log.channels
        if self.synth_clock:
            from rclpy.qos import DurabilityPolicy

            clock_qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
            self.publishers[CLOCK_TOPIC] = self.node.create_publisher(message_class(CLOCK_TYPE), CLOCK_TOPIC, clock_qos)
        self._handshakes: dict[str, list[Handshake]] = {}
        for h in options.handshakes:  # a state may be answered by several controllers
            self._handshakes.setdefault(h.stimulus, []).append(h)
        self.result = ReplayResult(answers={h.answer: [] for h in options.handshakes},
                                   timeouts={h.answer: 0 for h in options.handshakes})
        self._answer_stamps: dict[str, set[int]] = {h.answer: set() for h in options.handshakes}
        self._answer_subs = {}
        for h in options.handshakes:
            if h.answer in self._answer_subs:
                continue
            ch = self.log.channels.get(h.answer)
            type_name = ch.type_name if ch else "sensor_msgs/msg/JointState"
            qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
            self._answer_subs[h.answer] = self.node.create_subscription(
                message_class(type_name, h.answer), h.answer, lambda data, t=h.answer: self._on_answer(t, data), qos, raw=True
            )

    def _on_answer(self, topic: str, data: bytes) -> None:
        if self.options.key is not None and topic in SIGNED:
            data = convert.untagged(data, self.options.key, topic) or data
        stamp = stamp_of(data)[0] if any(h.answer == topic and h.match is Match.STAMP for h in self.options.handshakes) else -1
        self.result.answers[topic].append(RawMessage(topic, stamp, bytes(data)))
        self._answer_stamps[topic].add(stamp)

    # ---- spinning helpers ----------------------------------------------------------------
    def _spin_until(self, executor, cond, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while not cond():
            left = end - time.monotonic()
            if left <= 0:
                return False
            executor.spin_once(timeout_sec=min(left, 0.01))
        return True

    def wait_connected(self, executor) -> None:
        """Wait until every stimulus has a subscriber and every answer topic a publisher.

        Raises
        ------
        TimeoutError
            Naming the topics still unconnected after ``connect_timeout``.
        """
        stimuli = [self.publishers[h.stimulus] for h in self.options.handshakes]
        answers = list(self._answer_subs.values())
        n = self.options.wait_subscribers
        everyone = list(self.publishers.values()) if n > 0 else []

        def ready():
            return (all(p.get_subscription_count() > 0 for p in stimuli) and all(s.get_publisher_count() > 0 for s in answers)
                    and all(p.get_subscription_count() >= n for p in everyone))

        if not self._spin_until(executor, ready, self.options.connect_timeout):
            lonely = [p.topic_name for p in stimuli if p.get_subscription_count() == 0]
            lonely += [s.topic_name for s in answers if s.get_publisher_count() == 0]
            lonely += [p.topic_name for p in everyone if p.get_subscription_count() < n]
            raise TimeoutError(f"replay: no peer on {lonely} after {self.options.connect_timeout:g} s")

    def _publish(self, m: RawMessage) -> None:
        data = m.data
        if self.options.key is not None and m.topic in SIGNED:
            data = convert.signed_again(self.options.key, m.topic, data)
        self.publishers[m.topic].publish(data)
        self.result.published += 1

    def _await_answer(self, executor, h: Handshake, m: RawMessage, before: int) -> None:
        if h.match is Match.STAMP:
            stamp = stamp_of(m.data)[0]
            cond = lambda: stamp in self._answer_stamps[h.answer]  # noqa: E731
        else:
            cond = lambda: len(self.result.answers[h.answer]) > before  # noqa: E731
        if not self._spin_until(executor, cond, self.options.answer_timeout):
            self.result.timeouts[h.answer] += 1

    def run(self, executor=None, stop=lambda: False) -> ReplayResult:
        """Replay once (or until ``stop()`` with ``loop``); returns the result.

        ``executor`` must spin this replayer's node (it is added if missing); in tests the
        controller under test spins on the same executor.
        """
        from rclpy.executors import SingleThreadedExecutor

        if executor is None:
            executor = SingleThreadedExecutor(context=self.context)
        if self.node not in executor.get_nodes():
            executor.add_node(self.node)
        self.wait_connected(executor)
        self._spin_until(executor, lambda: False, self.options.delay)
        clock_cls = message_class(CLOCK_TYPE)
        from rclpy.serialization import serialize_message

        wall0 = time.monotonic()
        while True:
            t0 = None  # log time of the first replayed message
            start = time.monotonic()
            last_clock = None
            for m in read_raw(self.path, sorted(self.topics), self.options.allow_truncated):
                if stop():
                    break
                t0 = m.log_time if t0 is None else t0
                if math.isfinite(self.options.rate):
                    target = start + (m.log_time - t0) / NS / self.options.rate
                    self._spin_until(executor, lambda: time.monotonic() >= target, max(0.0, target - time.monotonic()) + 1.0)
                if self.synth_clock and m.log_time != last_clock:
                    sec, nsec = divmod(m.log_time, NS)
                    msg = clock_cls()
                    msg.clock.sec, msg.clock.nanosec = int(sec), int(nsec)
                    self.publishers[CLOCK_TOPIC].publish(serialize_message(msg))  # Clock has no sequences: exact bytes
                    last_clock = m.log_time
                waits = self._handshakes.get(m.topic, [])
                before = [len(self.result.answers[h.answer]) for h in waits]
                self._publish(m)
                for h, n in zip(waits, before):
                    self._await_answer(executor, h, m, n)
                if not waits:
                    executor.spin_once(timeout_sec=0)
            self.result.loops += 1
            if not self.options.loop or stop():
                break
        self.result.wall_time_s = time.monotonic() - wall0
        return self.result

    def destroy(self) -> None:
        self.node.destroy_node()


def replay(log: str | Path, options: ReplayOptions = ReplayOptions(), stop=lambda: False) -> ReplayResult:
    """Replay ``log`` in the default rclpy context (call after ``rclpy.init``)."""
    r = Replayer(log, options)
    try:
        return r.run(stop=stop)
    finally:
        r.destroy()


def describe(log: str | Path, topics: Optional[Sequence[str]] = None) -> list[dict[str, Any]]:
    """Topics, types and counts of a log (for ``--list``)."""
    contents = scan_log(log, allow_truncated=True)
    counts = contents.counts
    return [{"topic": t, "type": c.type_name, "count": counts[t]} for t, c in sorted(contents.channels.items())
            if topics is None or t in topics]
