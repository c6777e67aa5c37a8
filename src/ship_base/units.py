"""Units and angles, in one place: the project computes in SI and radians; these convert at the edges.

Names say their direction: ``DEG`` is radians per degree (``30 * DEG`` is 30 deg in rad), ``KNOT``
metres per second per knot, ``NMI`` metres per nautical mile, ``NS`` nanoseconds per second
(stamps are integer nanoseconds of sim time; ``t_ns / NS`` is seconds).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

DEG = math.pi / 180.0  #: rad per deg
NMI = 1852.0  #: m per international nautical mile
KNOT = NMI / 3600.0  #: (m/s) per kn
NS = 1_000_000_000  #: ns per s (an integer, so stamp arithmetic stays exact)
DEG_PER_MIN = DEG / 60.0  #: (rad/s) per (deg/min), the unit of a rate of turn on the bridge


def wrap_to_pi(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap an angle [rad] to [-pi, pi): the shortest way round.

    A Python float (or numpy scalar) stays a float, computed without numpy: the nodes call this
    on every message, where numpy's per-call overhead was the larger part of the work.
    """
    if isinstance(angle, (float, int)):
        return (angle + math.pi) % (2.0 * math.pi) - math.pi
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def wrap_to_2pi(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap an angle [rad] to [0, 2 pi): a compass heading or course (a float stays a float)."""
    return angle % (2.0 * math.pi)


def same_angle(a: Optional[float], b: Optional[float]) -> bool:
    """Whether two headings [rad] are equal modulo 2 pi (None equals nothing)."""
    return a is not None and b is not None and abs(float(wrap_to_pi(a - b))) < 1e-9
