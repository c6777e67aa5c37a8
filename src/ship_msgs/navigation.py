"""The navigation messages of the contract as CDR bytes (REP-103/105/145, NED and FRD): odometry, IMU, fix, twists.

What the plant's ``/ship/odom`` and the sensors node's ``/sensors/*`` carry, written by the project's own
CDR encoder (:mod:`ship_msgs.cdr`) so that a log repeats to the bit. Angles [rad], SI, variances in SI
squared; ``-1`` in a covariance's first element where a quantity is not measured (REP-145).
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

from sensor_msgs.msg import NavSatFix, NavSatStatus

from ship_msgs import cdr


def odometry_bytes(ns: int, frame: str, child_frame: str, north: float, east: float, heading: float, roll: float,
                   surge: float, sway: float, roll_rate: float, yaw_rate: float) -> bytes:
    """``/ship/odom`` as CDR bytes: position [m] in the NED ``frame``, attitude, body velocities [m/s, rad/s].

    The orientation is the body frame's in the NED frame, rotations z-y-x (heading psi, no pitch,
    roll phi): ``q = q_z(psi) q_x(phi)`` (Fossen's unit quaternion from Euler angles, theta = 0).
    """
    return cdr.encode_odometry(ns, frame, child_frame, (north, east, 0.0), attitude(heading, roll), (surge, sway, 0.0),
                               (roll_rate, 0.0, yaw_rate))


def attitude(heading: float, roll: float) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w) of the body frame in NED: z-y-x rotations, heading psi, no pitch, roll phi,
    ``q = q_z(psi) q_x(phi)`` (Fossen's unit quaternion from Euler angles, theta = 0)."""
    cp, sp = math.cos(0.5 * heading), math.sin(0.5 * heading)
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    return (sr * cp, sr * sp, cr * sp, cr * cp)


#: A covariance entry of a component that is not measured (sensor_msgs/Imu's convention for a whole field, element 0).
NOT_MEASURED = -1.0


def _diagonal(variances: Sequence[float]) -> list[float]:
    n = len(variances)
    out = [0.0] * (n * n)
    for i, v in enumerate(variances):
        out[i * n + i] = float(v)
    return out


def imu_bytes(ns: int, frame: str, heading: float, roll: float, roll_rate: float, yaw_rate: float,
              variances: Mapping[str, float]) -> bytes:
    """``/sensors/imu`` (REP-145, NED/FRD): attitude from the compass and the MRU, rates from the MRU and the rate sensor.

    ``variances``: the error variance of each channel (``heading``, ``roll``, ``roll_rate``, ``rate_of_turn``)
    [rad^2, rad^2/s^2]. Pitch, which the plant does not model, reads 0 with the roll's accuracy (an MRU
    measures both alike); the linear acceleration is not measured (its covariance's element 0 is -1).
    """
    v = variances
    return cdr.encode_imu(ns, frame, attitude(heading, roll), _diagonal((v["roll"], v["roll"], v["heading"])),
                          (roll_rate, 0.0, yaw_rate), _diagonal((v["roll_rate"], v["roll_rate"], v["rate_of_turn"])),
                          (0.0, 0.0, 0.0), [NOT_MEASURED] + [0.0] * 8)


def nav_sat_fix_bytes(ns: int, frame: str, lat_deg: float, lon_deg: float, var_north: float, var_east: float) -> bytes:
    """``/sensors/fix``: a GNSS fix at ``lat_deg``, ``lon_deg`` (WGS84), altitude not measured (NaN), covariance in ENU [m^2]."""
    return cdr.encode_nav_sat_fix(ns, frame, NavSatStatus.STATUS_FIX, NavSatStatus.SERVICE_GPS, lat_deg, lon_deg, math.nan,
                                  _diagonal((var_east, var_north, math.nan)), NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN)


def velocity_over_ground_bytes(ns: int, frame: str, course: float, speed: float, var_course: float, var_speed: float) -> bytes:
    """``/sensors/velocity_over_ground``: course [rad] and speed [m/s] over ground as (north, east) [m/s], with their covariance.

    The covariance of (v_n, v_e) = speed (cos, sin) course is ``J diag(var_speed, var_course) J'`` with
    ``J`` the derivative by (speed, course); z and the angular components are not measured (-1).
    """
    c, s = math.cos(course), math.sin(course)
    jn, je = (c, -speed * s), (s, speed * c)
    cov = [NOT_MEASURED if i == j else 0.0 for i in range(6) for j in range(6)]
    cov[0] = jn[0] ** 2 * var_speed + jn[1] ** 2 * var_course
    cov[7] = je[0] ** 2 * var_speed + je[1] ** 2 * var_course
    cov[1] = cov[6] = jn[0] * je[0] * var_speed + jn[1] * je[1] * var_course
    return cdr.encode_twist_with_covariance(ns, frame, (speed * c, speed * s, 0.0), (0.0, 0.0, 0.0), cov)


def speed_log_bytes(ns: int, frame: str, speed: float, variance: float) -> bytes:
    """``/sensors/speed_log``: the surge speed through the water [m/s] in the body frame; the other components not measured (-1)."""
    cov = [NOT_MEASURED if i == j else 0.0 for i in range(6) for j in range(6)]
    cov[0] = variance
    return cdr.encode_twist_with_covariance(ns, frame, (speed, 0.0, 0.0), (0.0, 0.0, 0.0), cov)
