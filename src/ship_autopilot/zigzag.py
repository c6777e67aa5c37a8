"""The zigzag manoeuvre (Kempf's Z-test, IMO MSC.137(76) and MSC/Circ.1053): its rudder law and its figures.

An ``a/b`` zigzag holds the rudder at ``a`` degrees to one side until the heading has changed by
``b`` degrees from the base course, then puts it ``a`` degrees to the other side, and so on. The
rudder law is a state machine fed with headings (:class:`Zigzag`); what the standard reads from
the record, the overshoot angles and the times of the reversals, is :func:`zigzag_figures`. Both
are ROS-free: the identification (:mod:`ship_autopilot.identify`) and the trials run on them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ship_base.units import DEG, wrap_to_pi


@dataclass(frozen=True)
class ZigzagSpec:
    """An ``a/b`` zigzag.

    Attributes
    ----------
    rudder : float
        Rudder angle ``a`` ordered to either side [rad], e.g. ``10 * DEG`` for a 10/10 zigzag.
    heading : float
        Heading change ``b`` from the base course that reverses the rudder [rad].
    reversals : int
        Rudder reversals before the manoeuvre ends (the standard's first and second overshoots
        need two; an identification wants four or more).
    starboard_first : bool
        The first rudder order to starboard (positive), as the standard's first execute.
    """

    rudder: float
    heading: float
    reversals: int = 4
    starboard_first: bool = True

    def __post_init__(self) -> None:
        if not 0.0 < self.rudder <= math.radians(45.0):
            raise ValueError(f"zigzag rudder: expected 0 < a <= 45 deg, found {math.degrees(self.rudder):.3g} deg")
        if not 0.0 < self.heading <= math.radians(45.0):
            raise ValueError(f"zigzag heading: expected 0 < b <= 45 deg, found {math.degrees(self.heading):.3g} deg")
        if self.reversals < 1:
            raise ValueError(f"zigzag reversals: expected at least 1, found {self.reversals}")


@dataclass
class Zigzag:
    """The rudder law of a zigzag about ``base`` [rad]: feed it headings, it gives the rudder order.

    Attributes
    ----------
    spec : ZigzagSpec
    base : float
        Base course [rad]: the heading the manoeuvre starts on.
    side : int
        +1 while the rudder order is to starboard, -1 to port.
    reversal_times : list of float
        Sim times of the rudder reversals [s].
    """

    spec: ZigzagSpec
    base: float
    side: int = 0
    reversal_times: list = field(default_factory=list)

    def __post_init__(self) -> None:
        self.side = 1 if self.spec.starboard_first else -1

    @property
    def done(self) -> bool:
        """The manoeuvre has made all its reversals."""
        return len(self.reversal_times) >= self.spec.reversals

    def command(self, t: float, heading: float) -> float:
        """The rudder order [rad] for the heading [rad] at sim time ``t`` [s]; a reversal when it has turned ``b``."""
        deviation = wrap_to_pi(heading - self.base)
        if self.side * deviation >= self.spec.heading and not self.done:
            self.side = -self.side
            self.reversal_times.append(t)
        return self.side * self.spec.rudder


@dataclass(frozen=True)
class ZigzagFigures:
    """What the standard reads from a zigzag's record.

    Attributes
    ----------
    overshoots : tuple of float
        Overshoot angle after each reversal [rad]: how far the heading went past ``b`` before it
        turned back (the first and second overshoot angles of MSC.137(76) are the first two).
    reversal_times : tuple of float
        Sim times of the reversals [s].
    """

    overshoots: tuple
    reversal_times: tuple


def zigzag_figures(t: np.ndarray, heading: np.ndarray, base: float, spec: ZigzagSpec, reversal_times) -> ZigzagFigures:
    """The overshoot angles of a zigzag record.

    Parameters
    ----------
    t, heading : array
        Sim time [s] and heading [rad] of the record.
    base : float
        Base course [rad].
    spec : ZigzagSpec
    reversal_times : sequence of float
        The law's reversals (:attr:`Zigzag.reversal_times`).

    Returns
    -------
    ZigzagFigures
        After reversal ``i`` the heading deviation peaks on the side it was going; the overshoot is
        that peak beyond ``b``. A reversal whose peak the record does not reach (still turning at
        its end) has none.
    """
    t = np.asarray(t, dtype=float)
    deviation = wrap_to_pi(np.asarray(heading, dtype=float) - base)
    times = list(reversal_times)
    side = 1.0 if spec.starboard_first else -1.0
    out = []
    for i, t_rev in enumerate(times):
        window = (t >= t_rev) & (t <= (times[i + 1] if i + 1 < len(times) else np.inf))
        peak = int(np.argmax(np.where(window, side * deviation, -np.inf)))
        if peak == len(t) - 1:  # still turning when the record ends: no peak yet
            break
        out.append(float(side * deviation[peak]) - spec.heading)
        side = -side
    return ZigzagFigures(tuple(out), tuple(times))


def degrees(spec: ZigzagSpec) -> str:
    """The zigzag's name as the standard writes it, e.g. ``"10/10"``."""
    return f"{spec.rudder / DEG:.0f}/{spec.heading / DEG:.0f}"


@dataclass(frozen=True)
class ZigzagRun:
    """A sailed zigzag: the record at the vessel's control period, and the law's reversals.

    Attributes
    ----------
    t, heading, yaw_rate, rudder, order : array
        Sim time [s], heading [rad] (unwrapped), yaw rate [rad/s], steering angle and its order [rad].
    base : float
        Base course [rad].
    reversal_times : tuple of float
        [s]
    """

    t: np.ndarray
    heading: np.ndarray
    yaw_rate: np.ndarray
    rudder: np.ndarray
    order: np.ndarray
    base: float
    reversal_times: tuple

    def figures(self, spec: ZigzagSpec) -> ZigzagFigures:
        """The run's overshoots (:func:`zigzag_figures`)."""
        return zigzag_figures(self.t, self.heading, self.base, spec, self.reversal_times)


def sail_zigzag(vessel, spec: ZigzagSpec, base: float = 0.0, settle: float = 1.0, t_max: float = 3600.0) -> ZigzagRun:
    """Sail ``spec`` with ``vessel`` (a :class:`ship_sim.vessel.Vessel`) from a straight course ``base`` [rad].

    The vessel's steering command follows the law each control period; its other commands stay at
    zero. The run ends when the last reversal's overshoot has peaked and ``settle`` of the time since
    the first reversal has passed again (an identification wants the response after it), or at ``t_max`` [s].
    """
    dt = vessel.sample_period
    i_yaw, i_steer = vessel.joint_names.index("yaw"), vessel.joint_names.index(vessel.steering_joint)
    i_cmd = vessel.command_names.index(vessel.steering_joint)
    law = Zigzag(spec, base)
    x = vessel.initial_state(base)
    u = [0.0] * len(vessel.command_names)
    n = int(round(t_max / dt))
    rows = np.empty((n + 1, 5))
    end = n
    for k in range(n + 1):
        t = k * dt
        position, velocity = vessel.joint_state(t, x, u)
        u[i_cmd] = law.command(t, float(position[i_yaw]))
        rows[k] = (t, position[i_yaw], velocity[i_yaw], position[i_steer], u[i_cmd])
        if law.done and end == n:
            first, last = law.reversal_times[0], law.reversal_times[-1]
            end = min(n, k + int(round(settle * (last - first) / max(spec.reversals - 1, 1) / dt)))
        if k >= end:
            break
        x = vessel.step(t, x, tuple(u))
    rows = rows[: k + 1]
    return ZigzagRun(rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4], base, tuple(law.reversal_times))
