"""Autopilot settings and supervision, ROS-free: turn-rate reference, off-heading alarm, gyro watchdog, rejected input.

Behaviour (documented in the README's fault table):

- **Off heading**: |heading error| above ``off_heading_limit`` raises a WARN. It is suppressed while a
  commanded turn is in progress, i.e. from a setpoint change that puts the ship off heading until the
  heading first comes within the limit of the new course.
- **Gyro stale**: while no valid gyro state has arrived for less than ``gyro_timeout`` (sim time) the
  autopilot holds its last command (a glitch must not jerk the rudder); after that it commands
  midships and raises an ERROR, so a ship with a dead gyro goes straight instead of circling on a
  held helm. The alarm clears with the next valid state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

from ship_autopilot.heading_filter import WaveFilterSettings
from ship_autopilot.reference import TurnRateReference
from ship_autopilot.track import LosParams, TrackLimits
from ship_base.alarms import AlarmName, AlarmPanel, Level
from ship_base.config import setting
from ship_base.units import DEG


@dataclass(frozen=True)
class AutopilotConfig:
    """``config/autopilot/<name>.yaml``: course reference and supervision.

    Attributes
    ----------
    turn_rate : TurnRateReference or None
        Rate-of-turn limited course reference; None steps the setpoint as paper 1 does.
    track : LosParams or None
        Track control's guidance and wheel-over settings; None: this autopilot has no track mode
        (a route is refused).
    track_limits : TrackLimits
        Track-control alarm limits.
    off_heading_limit : float
        Off-heading alarm threshold [rad].
    gyro_timeout : float
        Sim seconds without a valid gyro state before the alarm and midships.
    rejected_clear : float
        Sim seconds without a rejected input before that alarm clears.
    wave_filter : WaveFilterSettings or None
        The wave filter the autopilot steers through when it reads instruments (not the plant's true
        state); None: it reads the instruments' values directly.
    """

    turn_rate: Optional[TurnRateReference] = setting("turn_rate", default=None)
    track: Optional[LosParams] = setting("track", default=None)
    track_limits: TrackLimits = setting("track_limits", default=TrackLimits())
    off_heading_limit: float = setting("off_heading_limit_deg", scale=DEG, lo=5.0, hi=30.0, expect="an off-heading alarm limit in deg", default=10.0 * DEG)
    gyro_timeout: float = setting("gyro_timeout_s", lo=0.0, hi=600.0, lo_open=True, expect="a gyro timeout in s", default=2.0)
    rejected_clear: float = setting("rejected_clear_s", lo=0.0, hi=3600.0, lo_open=True, expect="a time in s", default=10.0)
    wave_filter: Optional[WaveFilterSettings] = setting("wave_filter", default=None)


@dataclass
class Supervisor:
    """Tracks the autopilot's alarms from the events the node sees (times in sim seconds)."""

    config: AutopilotConfig
    panel: AlarmPanel = field(default_factory=lambda: AlarmPanel("autopilot"))
    turning: bool = False
    last_valid_state: Optional[float] = None
    last_rejected: Optional[float] = None
    rejected: int = 0

    def on_setpoint(self, error: float) -> None:
        """A new course was accepted; ``error`` is the heading error to it [rad]."""
        self.turning = abs(error) > self.config.off_heading_limit
        self.panel.clear(AlarmName.OFF_HEADING, "new course set")

    def on_valid_state(self, now: float, error: Optional[float]) -> None:
        """A valid gyro state at ``now``; ``error`` [rad] is None before a course is set."""
        self.last_valid_state = now
        self.panel.clear(AlarmName.GYRO_TIMEOUT, "gyro back")
        if error is None:
            return
        within = abs(error) <= self.config.off_heading_limit
        if self.turning and within:
            self.turning = False
        if not self.turning and not within:
            self.panel.raise_(AlarmName.OFF_HEADING, f"off heading by {math.degrees(error):+.1f} deg", Level.WARN,
                              error_deg=f"{math.degrees(error):.2f}", limit_deg=f"{math.degrees(self.config.off_heading_limit):.1f}")
        elif within:
            self.panel.clear(AlarmName.OFF_HEADING, "back on heading")

    def gyro_stale(self, now: float) -> bool:
        """True once no valid state has come for ``gyro_timeout``; raises the alarm then."""
        if self.last_valid_state is None or now - self.last_valid_state < self.config.gyro_timeout:
            return False
        self.panel.raise_(AlarmName.GYRO_TIMEOUT, f"no valid gyro state for {now - self.last_valid_state:.1f} s; rudder to midships",
                          Level.ERROR)
        return True

    def on_rejected(self, now: float, what: str, reason: str) -> None:
        self.rejected += 1
        self.last_rejected = now
        self.panel.raise_(AlarmName.REJECTED_INPUT, f"rejected {what}: {reason}", Level.WARN, count=self.rejected)

    def tick(self, now: float) -> None:
        """Time-based clearing (call on every state)."""
        if self.last_rejected is not None and now - self.last_rejected >= self.config.rejected_clear:
            self.panel.clear(AlarmName.REJECTED_INPUT, f"no rejected input for {self.config.rejected_clear:g} s ({self.rejected} rejected in all)")
            self.last_rejected = None
