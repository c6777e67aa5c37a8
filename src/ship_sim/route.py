"""A route of waypoints and its geometry, ROS-free: legs, path angles, along- and cross-track distance.

Shared by the scenario (which lists a route and must refuse a bad one when it is loaded) and by
track control (:mod:`ship_autopilot.track`, which steers along it). NED: north, east in metres;
angles clockwise from north. Sign conventions are Fossen's (see :func:`cross_track`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ship_base.units import wrap_to_pi


class TrackError(ValueError):
    """A route, a track-control setting or an input is not what track control can use."""


# ---- route ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Leg:
    """A straight leg of a route, from waypoint ``index`` to waypoint ``index + 1``.

    Attributes
    ----------
    index : int
        Leg number (0 for the first leg).
    start, end : tuple of float
        (north, east) of its waypoints [m].
    alpha : float
        Path angle alpha_k = atan2(dE, dN) [rad, -pi..pi], clockwise from north.
    length : float
        [m], > 0.
    """

    index: int
    start: tuple[float, float]
    end: tuple[float, float]
    alpha: float
    length: float


@dataclass(frozen=True, eq=False)
class Route:
    """Waypoints of a track (eq=False: an array field has no single truth value).

    Parameters
    ----------
    waypoints : array_like, shape (n, 2)
        (north, east) [m] of each waypoint, n >= 2, finite, no two consecutive ones equal and no
        leg that doubles back on the previous one (a 180 deg turn has no wheel-over point). Stored
        as a read-only float array.

    Raises
    ------
    TrackError
        Naming the shape, the index or the waypoints at fault.
    """

    waypoints: np.ndarray
    legs: tuple[Leg, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        try:
            wp = np.array(self.waypoints, dtype=float)
        except (TypeError, ValueError) as exc:
            raise TrackError(f"route: expected an (n, 2) array of (north, east) in m, found {self.waypoints!r:.60}") from exc
        if wp.ndim != 2 or wp.shape[1] != 2 or wp.shape[0] < 2:
            raise TrackError(f"route: expected an (n, 2) array of (north, east) in m with n >= 2, found shape {wp.shape}")
        bad = np.flatnonzero(~np.all(np.isfinite(wp), axis=1))
        if bad.size:
            raise TrackError(f"route: waypoint {bad[0]} must be finite, found {tuple(wp[bad[0]])}")
        d = np.diff(wp, axis=0)
        length = np.hypot(d[:, 0], d[:, 1])
        same = np.flatnonzero(length == 0.0)
        if same.size:
            i = int(same[0])
            raise TrackError(f"route: waypoints {i} and {i + 1} must differ (a leg needs a length), found both at {tuple(wp[i])}")
        alpha = np.arctan2(d[:, 1], d[:, 0])
        turn = np.abs(wrap_to_pi(np.diff(alpha)))
        back = np.flatnonzero(turn > math.pi - 1e-9)
        if back.size:
            i = int(back[0]) + 1
            raise TrackError(f"route: the leg from waypoint {i} doubles back on the leg before it (a 180 deg turn at waypoint {i}); "
                             "expected a course change below 180 deg")
        wp.flags.writeable = False
        legs = tuple(Leg(i, (float(wp[i, 0]), float(wp[i, 1])), (float(wp[i + 1, 0]), float(wp[i + 1, 1])), float(alpha[i]),
                         float(length[i])) for i in range(len(d)))
        object.__setattr__(self, "waypoints", wp)
        object.__setattr__(self, "legs", legs)

    @property
    def n_legs(self) -> int:
        return len(self.legs)

    def leg(self, i: int) -> Leg:
        """Leg ``i`` (0-based, from waypoint i to waypoint i + 1)."""
        if not 0 <= i < len(self.legs):
            raise TrackError(f"route: leg index must be 0..{len(self.legs) - 1}, found {i}")
        return self.legs[i]

    def turn(self, i: int) -> float:
        """Course change at the end of leg ``i`` [rad, -pi..pi), positive to starboard; 0 after the last leg."""
        if i == len(self.legs) - 1:
            return 0.0
        return float(wrap_to_pi(self.leg(i + 1).alpha - self.leg(i).alpha))


def cross_track(leg: Leg, north, east):
    """Along-track distance and cross-track error of a position relative to a leg.

    Fossen's path-fixed frame (ch. 12: the position rotated by the path angle)::

        s =  (N - N_k) cos(alpha_k) + (E - E_k) sin(alpha_k)
        e = -(N - N_k) sin(alpha_k) + (E - E_k) cos(alpha_k)

    Parameters
    ----------
    leg : Leg
    north, east : float or ndarray
        Position [m].

    Returns
    -------
    s : float or ndarray
        Along-track distance from the leg's start [m], positive towards its end.
    e : float or ndarray
        Cross-track error [m], positive to starboard of the leg (right of it, looking along it).
    """
    c, s_ = math.cos(leg.alpha), math.sin(leg.alpha)
    dn, de = north - leg.start[0], east - leg.start[1]
    return dn * c + de * s_, -dn * s_ + de * c
