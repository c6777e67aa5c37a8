"""What a topic of the contract is: its name, type, one writer, readers, QoS, units, and whether its link is signed.

:class:`Topic` and :class:`Qos` are declared here; the contract itself, every topic of the graph, is
:mod:`ship_msgs.topics`.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from enum import Enum
from typing import Any

#: Depth of the reader queues on topics outsiders may write (commands, setpoints) and of the recorder's:
#: a burst is counted and logged, not dropped.
INBOUND_DEPTH = 10_000

#: Deepest queue of a node's reader of the graph's own topics (:meth:`Qos.subscriber`).
READER_DEPTH = 1000

#: The infinite duration of rmw (deadline, lifespan, lease), as rosbag2 writes it.
INFINITE = {"sec": 9223372036, "nsec": 854775807}


class Durability(Enum):
    VOLATILE = "volatile"
    TRANSIENT_LOCAL = "transient_local"


@dataclass(frozen=True)
class Qos:
    """The QoS a topic's publisher offers: reliable, keep-last.

    The graph's per-step topics (:data:`PER_STEP`) keep the last 10,000 samples, volatile: how far the
    passive recorder may fall behind a lockstep plant before a state is lost to it, and nobody waits
    for it (flow control by DDS history and reliability). Measured here with a reader held back for
    12 s (3 ms a sample) while the writer sent 20,000 samples at some 1,100 a second: a history of
    1,000 lost 9,497 of them, one of 10,000 lost 368, keep-all none, but keep-all cost the lockstep
    graph 30 % of its speed (graph steps against ping-pong round trips 0.42 against 0.59 on the ore
    carrier, ``scripts/bench_graph.py``). A log that misses states says so in its summary. Other topics keep the last ``depth``,
    TRANSIENT_LOCAL where a late reader wants history (the alarms). The nodes subscribe VOLATILE (no
    stale history into a controller), so a stock ``ros2 topic pub`` (volatile) talks to them and
    ``ros2 topic echo`` hears them. Topics that users publish (the setpoint) are volatile end to end.
    """

    depth: int = 1000
    durability: Durability = Durability.TRANSIENT_LOCAL
    latched: bool = False  # the last value is the message (subscribers want it on joining)

    def _profile(self, durability) -> Any:
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=self.depth, reliability=ReliabilityPolicy.RELIABLE, durability=durability)

    def to_rclpy(self) -> Any:
        """The offered ``rclpy.qos.QoSProfile`` (for publishers)."""
        from rclpy.qos import DurabilityPolicy

        return self._profile(DurabilityPolicy[self.durability.name])

    def subscriber(self, depth: int | None = None) -> Any:
        """The profile a node subscribes with: volatile, so it never gets a replay of old messages.

        Latched topics (``set_course``) keep transient-local: their last value is the point.
        ``depth``: a deeper queue where outsiders may write (:data:`INBOUND_DEPTH`); else at most
        :data:`READER_DEPTH`, whatever the writers keep for the recorder: a live controller that a loaded host
        holds back must not work through a backlog of old states (with the writers' 10,000, the live tests'
        controllers beside two busy loops steered a minute behind the ship).
        """
        from rclpy.qos import DurabilityPolicy

        profile = self._profile(DurabilityPolicy.TRANSIENT_LOCAL if self.latched else DurabilityPolicy.VOLATILE)
        profile.depth = depth if depth is not None else min(self.depth, READER_DEPTH)
        return profile

    def recorder(self) -> Any:
        """The recorder's profile: volatile, which matches every publisher (a transient-local reader is deaf to
        a volatile one, the ``ros2 topic pub`` default), with a queue as deep as the per-step writers' history, so
        a burst is logged, not dropped.

        The graph's own first messages are not lost to a volatile reader: the plant starts only once
        the recorder reads its state and every controller its command, plus a settle time for
        discovery on the reader's side.
        """
        from rclpy.qos import DurabilityPolicy

        profile = self._profile(DurabilityPolicy.VOLATILE)
        profile.depth = INBOUND_DEPTH
        return profile

    def to_rosbag2(self) -> dict[str, Any]:
        """The offered QoS as rosbag2 (metadata version 9) writes it."""
        return {
            "history": "keep_last",
            "depth": self.depth,
            "reliability": "reliable",
            "durability": self.durability.value,
            "deadline": dict(INFINITE),
            "lifespan": dict(INFINITE),
            "liveliness": "automatic",
            "liveliness_lease_duration": dict(INFINITE),
            "avoid_ros_namespace_conventions": False,
        }


#: The per-step topics' QoS: a deep history, volatile (see :class:`Qos`).
PER_STEP = Qos(depth=10_000, durability=Durability.VOLATILE)


@dataclass(frozen=True)
class Topic:
    """One entry of the contract.

    Attributes
    ----------
    name : str
        Topic name.
    type_name : str
        ROS type, ``pkg/msg/Type``.
    publisher : str
        Role that publishes it (``"user"`` for the human edge).
    subscribers : tuple of str
        Roles that subscribe (the recorder records every topic of the contract).
    units : str
        Units and meaning of the fields, for the README and ``--help``.
    frame : str
        ``header.frame_id`` (empty for unstamped messages).
    rate : str
        When it is published.
    qos : Qos
    signed : bool
        One of the graph's own links: every message carries the run's tag (:mod:`ship_msgs.auth`; in
        ``JointState.effort``, or a last ``KeyValue`` of ``/diagnostics``) and a message without it is refused.
    """

    name: str
    type_name: str
    publisher: str
    subscribers: tuple[str, ...]
    units: str
    frame: str
    rate: str
    qos: Qos = Qos()
    signed: bool = False

    @property
    def msg_class(self) -> type:
        """The Python message class (imports the ROS message package); see :func:`message_class`."""
        return message_class(self.type_name, self.name)


class TypeNotInstalled(ValueError):
    """A ROS message type whose Python class cannot be imported."""


def message_class(type_name: str, topic: str = "") -> type:
    """The installed Python class of ``pkg/msg/Type``.

    Raises
    ------
    TypeNotInstalled
        If the name is not ``pkg/msg/Type`` or the package or the type is not installed (naming ``topic``).
    """
    where = f" of topic {topic}" if topic else ""
    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise TypeNotInstalled(f"type {type_name!r}{where} is not a ROS 2 message type name (pkg/msg/Type)")
    pkg, _, name = parts
    try:
        module = importlib.import_module(f"{pkg}.msg")
    except ImportError:
        raise TypeNotInstalled(f"type {type_name}{where} is not installed (no Python package {pkg}.msg)") from None
    if not hasattr(module, name):
        raise TypeNotInstalled(f"type {type_name}{where} is not installed ({pkg}.msg has no {name})")
    return getattr(module, name)
