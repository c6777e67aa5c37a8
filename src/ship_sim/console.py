"""The console, ROS-free: the course in force, the officer's orders on their schedule, their acknowledgement.

The console (in the plant process) keeps the course in force. It plays the scenario's officer,
whose orders fall due at their times, and it is the one reader of ``/bridge/course_setpoint``,
where users order a course: every order, whatever its value, is the course in force from then
on, published at once on the latched ``/console/course_order`` (from which a restarted autopilot
reads it). In lockstep the state of an order's step waits for the autopilot's acknowledgement:
its announcement on ``/autopilot/set_course`` stamped with the order's stamp. When to wait, and
for how long, is the stepper's (:mod:`ship_sim.lockstep`). Stamps are integer sim nanoseconds.
"""

from __future__ import annotations

from typing import Optional, Sequence

from ship_base.units import NS, wrap_to_2pi
from ship_sim.scenario import SetpointEvent


class Console:
    """The course in force and the officer's schedule (module docstring).

    Parameters
    ----------
    setpoints : sequence of SetpointEvent
        The officer's orders, in time order.
    """

    def __init__(self, setpoints: Sequence[SetpointEvent]):
        self.setpoints = tuple(setpoints)
        self.next_event = 0
        self.course: Optional[float] = None  # the course in force [rad, 0..2 pi)
        self.awaiting_ack: Optional[int] = None  # lockstep: the stamp of the order the autopilot is to acknowledge

    def due(self, t_ns: int) -> list[SetpointEvent]:
        """The officer's orders due by sim time ``t_ns`` and not yet given, in order."""
        due = []
        while self.next_event < len(self.setpoints) and int(round(self.setpoints[self.next_event].time * NS)) <= t_ns:
            due.append(self.setpoints[self.next_event])
            self.next_event += 1
        return due

    def order(self, course: float) -> float:
        """An order (the officer's or a user's) [rad]: the course in force from now, compass-wrapped, as it goes out."""
        self.course = wrap_to_2pi(course)
        return self.course

    def acknowledged(self, stamp_ns: int) -> bool:
        """The autopilot announced a course stamped ``stamp_ns``: True when that acknowledges the order awaited."""
        if self.awaiting_ack is not None and stamp_ns == self.awaiting_ack:
            self.awaiting_ack = None
            return True
        return False
