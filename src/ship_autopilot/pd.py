"""The PD heading autopilot of paper 1, eq. 4: gains, the control law, and one control period with the course reference."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ship_base.config import ConfigError, load, read_yaml, resolve, setting

from ship_base.units import wrap_to_pi


@dataclass(frozen=True)
class PDGains:
    """Gains of eq. 4, ``delta* = -Kp (psi - psi_r) - Kd psi_dot``.

    Attributes
    ----------
    kp : float
        Proportional gain [rad of rudder per rad of heading error].
    kd : float
        Derivative gain [s] (rad of rudder per rad/s of yaw rate).
    """

    kp: float = setting("kp", lo=0.0, hi=1e6, expect="a non-negative proportional gain (rad/rad)")
    kd: float = setting("kd_s", lo=0.0, hi=1e7, expect="a non-negative derivative gain in s")


@dataclass(frozen=True)
class GainsFile:
    """A gains file in ``config/gains/``: the gains plus where they came from."""

    gains: PDGains = setting("gains")
    provenance: str = setting("provenance", default="hand-set")


def load_gains(name_or_path: str | Path) -> PDGains:
    """Load ``config/gains/<name>.yaml`` (or a path).

    The file holds ``gains: {kp, kd_s}`` and optional provenance; tuning scripts write more keys
    under ``tuning:``, which are kept for the reader and ignored here.
    """
    path = resolve(name_or_path, "gains")
    data: Any = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping with a 'gains' key, found {data!r}")
    data = {k: v for k, v in data.items() if k != "tuning"}
    if isinstance(data.get("provenance"), dict):
        data["provenance"] = str(data["provenance"])
    return load(GainsFile, data, str(path)).gains


def pd_rudder_command(
    heading: np.ndarray | float,
    heading_ref: np.ndarray | float,
    heading_rate: np.ndarray | float,
    kp: np.ndarray | float,
    kd: np.ndarray | float,
    rudder_limit: float,
) -> np.ndarray:
    """Rudder command of eq. 4, on the shortest way to the setpoint, clipped to the rudder limit.

    Parameters
    ----------
    heading, heading_ref : array_like
        Gyro heading psi and setpoint psi_r [rad]; the error is wrapped to [-pi, pi).
    heading_rate : array_like
        psi_dot from the gyro [rad/s].
    kp, kd : array_like
        Gains (broadcast: a population of gains evaluates at once).
    rudder_limit : float
        Command limit [rad].

    Returns
    -------
    ndarray
        delta* [rad]; positive turns to starboard.
    """
    error = wrap_to_pi(np.asarray(heading) - heading_ref)
    return np.clip(-kp * error - kd * np.asarray(heading_rate), -rudder_limit, rudder_limit)


@dataclass(frozen=True)
class CourseReference:
    """State of the autopilot's course reference: psi_d [rad, unwrapped] and its rate psi_d' [rad/s]."""

    heading: float
    rate: float = 0.0


def autopilot_command(
    heading: float,
    heading_rate: float,
    setpoint: float,
    reference: CourseReference,
    gains: PDGains,
    rudder_limit: float,
    turn_rate=None,
    dt: float = 0.0,
) -> tuple[float, CourseReference]:
    """One control period of the autopilot: eq. 4 on the reference course, and the reference one period on.

    Without a turn-rate model (``turn_rate=None``) the reference *is* the setpoint and this is
    exactly eq. 4, ``delta* = -Kp (psi - psi_r) - Kd psi_dot``. With a
    :class:`ship_autopilot.reference.TurnRateReference` the setpoint is approached at a limited rate
    of turn and its rate is fed forward, ``delta* = -Kp (psi - psi_d) - Kd (psi_dot - psi_d')``, as
    commercial autopilots turn (a settable rate of turn, ISO 11674).

    Parameters
    ----------
    heading, heading_rate : float
        Gyro psi [rad] and psi_dot [rad/s].
    setpoint : float
        Course to steer [rad].
    reference : CourseReference
        Reference state now.
    gains : PDGains
    rudder_limit : float
        [rad]
    turn_rate : TurnRateReference, optional
    dt : float
        Control period [s] over which the reference advances.

    Returns
    -------
    (command, next reference)
    """
    # plain floats, the same operations as pd_rudder_command in the same order (bit-identical, without numpy's call overhead)
    if turn_rate is None:
        error = wrap_to_pi(float(heading) - setpoint)
        command = min(max(-gains.kp * error - gains.kd * heading_rate, -rudder_limit), rudder_limit)
        return float(command), CourseReference(setpoint)
    from ship_autopilot.reference import reference_step

    error = wrap_to_pi(float(heading) - reference.heading)
    command = min(max(-gains.kp * error - gains.kd * (heading_rate - reference.rate), -rudder_limit), rudder_limit)
    target = reference.heading + float(wrap_to_pi(setpoint - reference.heading))  # the short way round
    psi_d, rate = reference_step(turn_rate, reference.heading, target, dt, reference.rate)
    return float(command), CourseReference(float(psi_d), float(rate))
