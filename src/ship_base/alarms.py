"""Bridge alarms: which conditions are active, ROS-free.

Each node keeps an :class:`AlarmPanel` and publishes its alarms on ``/diagnostics``
(``diagnostic_msgs/DiagnosticArray``, one ``DiagnosticStatus`` per alarm, name
``<node>/<alarm>``) whenever one is raised or cleared, as IMO's heading-control performance
standard (A.342(IX), MSC.64(67)) and ISO 11674 ask of an autopilot: an alarm is announced when it
starts, repeated while it lasts (every ``repeat`` seconds of sim time) and announced again, at
level OK, when it clears.
"""

from __future__ import annotations

import time

from dataclasses import dataclass, field
from enum import IntEnum


class Level(IntEnum):
    """``diagnostic_msgs/DiagnosticStatus`` levels."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


class AlarmName:
    """The alarms of the bridge (the names in ``/diagnostics``), in one place."""

    OFF_HEADING = "off_heading"
    GYRO_TIMEOUT = "gyro_timeout"
    COMMAND_TIMEOUT = "command_timeout"
    REJECTED_INPUT = "rejected_input"
    NO_VALID_GAINS = "no_valid_gains"
    CONTROLLER_LOST = "controller_lost"
    TIME_JUMP = "time_jump"
    FOREIGN_PUBLISHER = "foreign_publisher"  # a node outside the graph, or a second graph, publishes a machine topic
    FOREIGN_INPUT = "foreign_input"  # a message of another graph (its frame_id) was refused
    DESIGN_FAILED = "design_failed"  # a redesign asked for at run time failed; the gain in service stays
    AUTOTUNE = "autotune"  # an autotune runs (WARN: the autopilot sails a zigzag, then tunes); its end clears it with the outcome
    HEADING_MONITOR = "heading_monitor"  # the compass disagrees with the rate of turn (frozen, wandering): not steered on


@dataclass(frozen=True)
class Alarm:
    """One alarm condition: name, level, text and key/value details."""

    name: str
    level: Level
    message: str
    values: tuple[tuple[str, str], ...] = ()


@dataclass
class AlarmPanel:
    """Active alarms of one node and what changed since the last publication.

    Parameters
    ----------
    node : str
        Node name, the prefix of every alarm name.
    repeat : float
        Sim seconds between repetitions of an active alarm.
    """

    node: str
    repeat: float = 10.0
    active: dict[str, Alarm] = field(default_factory=dict)
    _pending: list[Alarm] = field(default_factory=list)
    _last_sent: float = -float("inf")
    raised_count: dict[str, int] = field(default_factory=dict)

    def raise_(self, name: str, message: str, level: Level = Level.WARN, announce: bool = False, **values: object) -> None:
        """Make ``name`` active (or update its text); announced at the next :meth:`due` if new, changed in level, or ``announce``."""
        alarm = Alarm(f"{self.node}/{name}", level, message, tuple((k, str(v)) for k, v in values.items()))
        old = self.active.get(name)
        self.active[name] = alarm
        if announce and old is not None and old.level == level:
            self._pending.append(alarm)
        elif old is None or old.level != level:
            self.raised_count[name] = self.raised_count.get(name, 0) + 1
            self._pending.append(alarm)

    def clear(self, name: str, message: str = "cleared") -> None:
        """End ``name`` if active; the clearing is announced at level OK."""
        if self.active.pop(name, None) is not None:
            self._pending.append(Alarm(f"{self.node}/{name}", Level.OK, message))

    def is_active(self, name: str) -> bool:
        return name in self.active

    def due(self, now: float) -> list[Alarm]:
        """Alarms to publish at sim time ``now``: changes, or every active one when a repeat is due."""
        if self._pending:
            out, self._pending = self._pending, []
            self._last_sent = now
            return out
        if self.active and now - self._last_sent >= self.repeat:
            self._last_sent = now
            return list(self.active.values())
        return []


@dataclass
class Throttle:
    """At most one ``True`` per ``period`` wall seconds: rate-limits a node's log lines, so a flood of
    bad messages does not flood the log (the alarms and counters still see every one)."""

    period: float = 1.0
    _last: float = -float("inf")

    def ready(self) -> bool:
        now = time.monotonic()
        if now - self._last > self.period:
            self._last = now
            return True
        return False
