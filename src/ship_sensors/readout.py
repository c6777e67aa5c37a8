"""The sensors node's core, ROS-free: the plant's true state in, what the ship's instruments give out.

:class:`SensorsCore` is fed each ``/ship/state`` (its stamp and joints) and steps the suite's
instruments (:class:`ship_sensors.suite.Instruments`) over the control periods since the last
state, so a sensor's clock follows sim time even if a state was missed (live). It returns a
:class:`Readout`: the channels with a new value in this period (the controllers' signed
``/sensors/measurements``), the actuators' angle indicators (exact), and what the standard topics
carry (the IMU's last values, a GNSS fix and velocity when one came, the speed log's value).

The truth each sensor measures, from the state (SI, NED): the compass the heading (``yaw``), the
rate-of-turn sensor its rate, the motion reference unit ``roll`` and its rate (0 on a vessel
that does not roll), the GNSS receiver the position (``north``, ``east``) and the course and speed
over ground of the velocity over ground (current included), the speed log the surge speed through
the water (the plant's constant U).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Optional

import numpy as np

from ship_sensors.suite import Instruments, SensorSuite

TWO_PI = 2.0 * math.pi

#: The channels of ``/sensors/measurements``: (sensor, its channel index) of each, in the message's order.
CHANNELS: dict[str, tuple[str, int]] = {
    "heading": ("heading", 0),
    "rate_of_turn": ("rate_of_turn", 0),
    "roll": ("motion", 0),
    "roll_rate": ("motion", 1),
    "north": ("gnss", 0),
    "east": ("gnss", 1),
    "course_over_ground": ("gnss", 2),
    "speed_over_ground": ("gnss", 3),
    "speed_through_water": ("speed_log", 0),
}
#: Channels that are compass angles, published wrapped to 0..2 pi.
COMPASS = ("heading", "course_over_ground")


@dataclass(frozen=True)
class Readout:
    """What the instruments give at one state.

    Attributes
    ----------
    stamp_ns : int
        The state's stamp [ns].
    channels : dict
        ``{channel: value}`` [SI] of every channel with a new value in this period (:data:`CHANNELS`),
        then the actuators' angles [rad] (indicators, exact, every period).
    held : dict
        The last value of every channel [SI] (the IMU's display: a value held between samples); a
        channel not measured yet is absent.
    gnss_fresh, log_fresh : bool
        A GNSS fix (position, course and speed) or a speed-log value came in this period.
    """

    stamp_ns: int
    channels: dict
    held: dict
    gnss_fresh: bool
    log_fresh: bool


def state_truth(joints: Mapping[str, tuple[float, float]], surge: float) -> dict[str, np.ndarray]:
    """The truth vector of each sensor from a ``/ship/state``'s joints ``{name: (position, velocity)}`` [SI]."""
    heading, yaw_rate = joints["yaw"]
    roll, roll_rate = joints.get("roll", (0.0, 0.0))
    (north, north_dot), (east, east_dot) = joints["north"], joints["east"]
    return {
        "heading": np.array([heading]),
        "rate_of_turn": np.array([yaw_rate]),
        "motion": np.array([roll, roll_rate]),
        "gnss": np.array([north, east, math.atan2(east_dot, north_dot), math.hypot(north_dot, east_dot)]),
        "speed_log": np.array([surge]),
    }


def error_variances(suite: SensorSuite) -> dict[str, float]:
    """The variance of each channel's error [SI^2]: bias squared plus the stationary std's square (noise, wander, steps)."""
    out = {}
    for channel, (sensor, i) in CHANNELS.items():
        block = getattr(suite, sensor)
        errors = getattr(block, block.CHANNELS[i]).errors()
        out[channel] = errors.bias**2 + errors.std**2
    return out


class SensorsCore:
    """The instruments of a run between states (module docstring).

    Parameters
    ----------
    suite : SensorSuite
    sample_period : float
        The plant's control period [s].
    seed : int
        The run's seed: every instrument's random stream is drawn from it.
    surge : float
        The ship's speed through the water U [m/s] (what the speed log measures).
    indicators : tuple of str
        The actuators whose angles every readout names (from the state's joints of those names).
    """

    def __init__(self, suite: SensorSuite, sample_period: float, seed: int, surge: float, indicators: tuple[str, ...] = ()) -> None:
        self.instruments = Instruments(suite, sample_period, seed=seed)
        self.variances = error_variances(suite)
        self.surge = surge
        self.indicators = indicators
        self.period_ns = int(round(sample_period * 1e9))
        self.last_ns: Optional[int] = None
        self.held: dict[str, float] = {}

    def state(self, stamp_ns: int, joints: Mapping[str, tuple[float, float]]) -> Optional[Readout]:
        """The readout at a state stamped ``stamp_ns``; None for a stamp not after the last (nothing to measure)."""
        if self.last_ns is not None and stamp_ns <= self.last_ns:
            return None
        periods = 1 if self.last_ns is None else max(1, int(round((stamp_ns - self.last_ns) / self.period_ns)))
        self.last_ns = stamp_ns
        truth = state_truth(joints, self.surge)
        fresh: set[str] = set()
        for _ in range(periods):  # a missed state (live): the sensors' clocks still step through it
            readings = self.instruments.step(truth)
            fresh |= {name for name, r in readings.items() if r.fresh}
        channels = {}
        for channel, (sensor, i) in CHANNELS.items():
            reading = readings[sensor]
            if reading.value is None:
                continue
            value = float(reading.value[i])
            if channel in COMPASS:
                value %= TWO_PI
            self.held[channel] = value
            if sensor in fresh:
                channels[channel] = value
        for name in self.indicators:
            channels[name] = float(joints[name][0])
        return Readout(stamp_ns, channels, dict(self.held), "gnss" in fresh, "speed_log" in fresh)
