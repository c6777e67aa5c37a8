"""The console's course in force, ROS-free: what the plant re-sends to an autopilot that lost it.

A real bridge keeps the ordered course on the console; the plant node plays that console. It
tracks the last valid setpoint on ``/bridge/course_setpoint`` (from the scenario's officer or a
user) and the course the autopilot last announced on ``/autopilot/set_course``, and sends the
course in force again

- every ``silent_period`` while the autopilot is silent, so a restarted autopilot hears it before
  it would engage on its own heading, and
- when the autopilot has announced another course for ``differ_period`` (it missed a setpoint).

Until a course is ordered nothing is sent: the autopilot steers the heading it engaged on, and
the console has nothing to hold against it. (Sending that heading back, as an earlier version
did, undid a user's first order that had reached the autopilot and not yet the console.)

Times are integer sim nanoseconds; angles radians in [0, 2 pi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

from ship_base.units import NS, same_angle


@dataclass
class CourseKeeper:
    """Course in force and when to re-send it.

    Attributes
    ----------
    differ_period : int
        Sim ns the autopilot may announce another course before the course in force is re-sent.
    silent_period : int
        Sim ns without an autopilot command after which it counts as silent, and between re-sends
        while it is.
    course : float or None
        Course in force [rad]: the last ordered one, None before any order.
    acked : float or None
        The course the autopilot last announced [rad].
    """

    differ_period: int = 2 * NS
    silent_period: int = NS // 2
    course: Optional[float] = None
    acked: Optional[float] = None
    _differs_since: Optional[int] = field(default=None, init=False, repr=False)
    _last_sent: Optional[int] = field(default=None, init=False, repr=False)

    def order(self, course: float) -> None:
        """A valid setpoint was ordered (seen on the bridge's topic, or sent by the scenario's officer) [rad]."""
        self.course = course % (2 * math.pi)
        self._differs_since = None  # the autopilot gets differ_period to take up the new order

    def announce(self, course: float) -> None:
        """The autopilot announced the course it steers [rad]."""
        self.acked = course % (2 * math.pi)

    def resend(self, t_ns: int, autopilot_silent: bool) -> Optional[float]:
        """The course to send again at sim time ``t_ns`` [rad], or None; call once per step.

        Parameters
        ----------
        t_ns : int
            Sim time [ns].
        autopilot_silent : bool
            The autopilot has not commanded for a while (dead, restarting).
        """
        if self.course is None:
            return None
        if same_angle(self.acked, self.course):
            self._differs_since = None
        elif self._differs_since is None:
            self._differs_since = t_ns
        differs = self._differs_since is not None and t_ns - self._differs_since >= self.differ_period
        interval = self.silent_period if autopilot_silent else self.differ_period
        if (autopilot_silent or differs) and (self._last_sent is None or t_ns - self._last_sent >= interval):
            self._last_sent = t_ns
            return self.course
        return None
