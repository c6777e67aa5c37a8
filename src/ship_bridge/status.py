"""The operator's status line of a live run: what the bridge shows, from the graph's own topics.

ROS-free: :class:`StatusBoard` is fed parsed messages (the live loop in :mod:`ship_bridge.bringup`
checks their tags and converts them: only the graph's own reach the board) and renders one line. Angles are shown in degrees, as on a bridge display; the
board keeps them in radians like the rest of the code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Mapping

from ship_base.alarms import AlarmName, Level


@dataclass
class StatusBoard:
    """The latest state, set course and active alarms of one graph.

    Parameters
    ----------
    steering_joint : str
        ``rudder`` (ore carrier) or ``pod`` (cruise ship).
    """

    steering_joint: str
    t: float = math.nan
    joints: dict[str, float] = field(default_factory=dict)
    course_deg: float = math.nan
    cross_track: float = math.nan  # [m], + starboard: the autopilot's, while it follows a route
    cross_track_t: float = -math.inf  # sim time of the state it came after [s]
    alarms: dict[str, tuple[int, str]] = field(default_factory=dict)  # name -> (level, message), active only
    autotune: str = ""  # the autopilot's autotune: where it is, or how it ended (its status message, any level)

    def state(self, ns: int, joints: Mapping[str, tuple[float, float]]) -> None:
        """A ``/ship/state`` of the graph's: stamp [ns] and ``{joint: (position, velocity)}`` [rad, rad/s]."""
        self.t = ns * 1e-9
        self.joints = {name: pv[0] for name, pv in joints.items()}

    def set_course(self, course_deg: float) -> None:
        """The course the autopilot announced on ``/autopilot/set_course`` [deg]."""
        self.course_deg = course_deg

    def cross_track_error(self, metres: float) -> None:
        """A ``/bridge/cross_track_error`` [m] (the autopilot sends it once a sim second in track mode)."""
        self.cross_track, self.cross_track_t = metres, self.t

    def diagnostics(self, statuses: Iterable[tuple[str, int, str]]) -> None:
        """A ``/diagnostics`` of the graph's: ``[(alarm name, level, message)]``; level OK clears the alarm."""
        for name, level, message in statuses:
            if name.endswith("/" + AlarmName.AUTOTUNE):
                self.autotune = message
            if level == Level.OK:
                self.alarms.pop(name, None)
            else:
                self.alarms[name] = (level, message)

    def line(self) -> str:
        """One line: sim time, heading, set course, steering, roll, fin, cross-track error (track mode), the autotune (once ordered)
        and the active alarms."""

        def deg(joint: str, fmt: str = "+6.1f") -> str:
            value = self.joints.get(joint)
            return "   -  " if value is None else format(math.degrees(value), fmt)

        if not self.joints:
            return "waiting for the plant's first state"
        heading = math.degrees(self.joints["yaw"]) if "yaw" in self.joints else math.nan
        parts = [f"t={self.t:8.1f} s",
                 f"heading {_course(heading)} deg",
                 f"set course {_course(self.course_deg)} deg",
                 f"{self.steering_joint} {deg(self.steering_joint)} deg",
                 f"roll {deg('roll')} deg"]
        if "fin" in self.joints:
            parts.append(f"fin {deg('fin')} deg")
        if self.t - self.cross_track_t <= 2.0:  # track mode: shown while the autopilot sends it
            parts.append(f"xte {self.cross_track:+6.0f} m")
        if self.autotune:
            parts.append(f"autotune: {self.autotune}")
        alarms = ", ".join(f"{name} ({Level(level).name})" for name, (level, _) in sorted(self.alarms.items()))
        parts.append(f"alarms: {alarms or 'none'}")
        return "  ".join(parts)


def _course(deg: float) -> str:
    """A course as a compass shows it: ``045.0``; 359.96 shows as ``000.0``; unknown ``  -  ``."""
    return "  -  " if not math.isfinite(deg) else format(round(deg, 1) % 360.0, "05.1f")
