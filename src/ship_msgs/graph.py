"""Who may publish on the graph's machine topics, who else does, and who holds the ROS domain: ROS-free rules.

A node asks the ROS graph (``get_publishers_info_by_topic``) which nodes publish on the watched
topics, once a second, and hands the answer to :class:`Intruders`, which names every publisher
that is not one of this graph's own nodes by name (a user's ``ros2 topic pub``, a tool, a vandal).
The node raises ``<node>/foreign_publisher`` with their names and clears it when they are gone.

This is a warning, not the graph's identity: node names are anyone's to take. What the graph acts
on is what carries the run's tag (:mod:`ship_msgs.auth`), and a second graph cannot start on the
domain (:func:`claims_before`). A second publisher under one of the graph's own names is therefore
not alarmed: it is the ghost of a node killed and restarted (its endpoints outlive it by the lease
time), or an impostor whose messages the tag refuses anyway.
"""

from __future__ import annotations

import hashlib
import os
import socket
from dataclasses import dataclass
from typing import Callable, Iterable, Mapping, Optional

from ship_msgs import topics as T


def expected_publishers(controllers: Iterable[str]) -> dict[str, frozenset[str]]:
    """``{topic: node names that publish it}`` for the watched topics of a graph running ``controllers``."""
    out = {T.STATE.name: frozenset({T.PLANT}), T.CLOCK.name: frozenset({T.PLANT}), T.MEASUREMENTS.name: frozenset({T.SENSORS})}
    for role, controller in T.CONTROLLERS.items():
        out[controller.command.name] = frozenset({role}) if role in controllers else frozenset()
    return out


@dataclass(frozen=True)
class Intrusion:
    """Publishers on one topic whose nodes are not the graph's own."""

    topic: str
    outsiders: tuple[str, ...]

    def describe(self) -> str:
        return f"{self.topic} is also published by node(s) {', '.join(self.outsiders)}, not of this graph"


#: The name rclpy reports for an endpoint whose node is not discovered yet (rmw_dds_common): a publisher seen
#: before its node's name, while a process starts, on a loaded host for a second or more. Not an intruder (yet):
#: a real outsider has its name at the next look.
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"


@dataclass
class Intruders:
    """The publishers a graph expects on each watched topic; :meth:`check` names the others."""

    expected: Mapping[str, frozenset[str]]

    def check(self, publishers: Mapping[str, Iterable[str]]) -> list[Intrusion]:
        """``publishers``: ``{topic: node name of each publisher}`` (a name twice for two publishers)."""
        out = []
        for topic, names in publishers.items():
            names = [n for n in names if n != UNKNOWN_NODE]
            own = self.expected.get(topic, frozenset())
            outsiders = tuple(sorted({n for n in names if n not in own}))
            if outsiders:
                out.append(Intrusion(topic, outsiders))
        return out


#: The node-name prefix of a bringup's claim on its ROS domain (``ship_bridge.claim.Claim``).
CLAIM_PREFIX = "ship_bridge_claim_"


def _host() -> str:
    return hashlib.sha256(socket.gethostname().encode()).hexdigest()[:8]


def claim_name(wall_ns: int, pid: int, host: Optional[str] = None) -> str:
    """The node name of a claim made at wall time ``wall_ns`` by process ``pid`` on ``host`` (a hash; default this host's)."""
    return f"{CLAIM_PREFIX}{wall_ns}_{pid}_{host or _host()}"


def parse_claim(name: str) -> Optional[tuple[int, int, str]]:
    """``(wall ns, pid, host)`` of a claim's node name, or None for any other name."""
    if not name.startswith(CLAIM_PREFIX):
        return None
    parts = name[len(CLAIM_PREFIX):].split("_")
    if len(parts) != 3 or not parts[0].isdigit() or not parts[1].isdigit():
        return None
    return int(parts[0]), int(parts[1]), parts[2]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        return True
    return True


def claims_before(mine: str, names: Iterable[str], alive: Callable[[int], bool] = _alive, host: Optional[str] = None) -> list[str]:
    """The claims among node ``names`` older than ``mine`` and still alive, oldest first: any makes ``mine`` give way.

    Older: made earlier (wall ns), ties broken by pid, then host. A claim of this host whose process
    is gone is stale (its node outlives a SIGKILL by the lease time); a claim of another host (a
    widened discovery range) is taken as alive.
    """
    me = parse_claim(mine)
    if me is None:
        raise ValueError(f"{mine!r} is not a claim's name")
    here = host or _host()
    older = []
    for name in set(names):
        other = parse_claim(name)
        if other is None or other >= me or (other[2] == here and not alive(other[1])):
            continue
        older.append((other, name))
    return [name for _, name in sorted(older)]
