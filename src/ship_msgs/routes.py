"""Routes on the contract's links: the users' ``/bridge/route`` (``nav_msgs/Path``) and the gateway's signed legs (joints).

Waypoints are (north, east) [m] in ``odom_ned``; every route read is validated (:class:`ship_msgs.convert.InvalidMessage`).
"""

from __future__ import annotations

import math
from typing import Sequence

from ship_msgs.convert import InvalidMessage, short
from ship_msgs.topics import WORLD_FRAME

#: Most waypoints a route may have; a longer path is refused unread.
MAX_WAYPOINTS = 1000
#: Largest waypoint coordinate accepted [m] (10,000 km: anything beyond is garbage, not a route).
MAX_WAYPOINT_M = 1e7


def route_message(waypoints: Sequence[Sequence[float]], frame: str = WORLD_FRAME):
    """A ``/bridge/route`` ``nav_msgs/Path`` of (north, east) waypoints [m] (tools, tests)."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path

    msg = Path()
    msg.header.frame_id = frame
    for north, east in waypoints:
        pose = PoseStamped()
        pose.header.frame_id = frame
        pose.pose.position.x, pose.pose.position.y = float(north), float(east)
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def read_route(msg, frames: Sequence[str]) -> list[tuple[float, float]]:
    """(north, east) waypoints [m] of a ``/bridge/route`` Path, validated; empty: leave track mode.

    Parameters
    ----------
    msg : nav_msgs.msg.Path
    frames : sequence of str
        ``header.frame_id`` values accepted (plain ``odom_ned`` and the graph's own).

    Raises
    ------
    InvalidMessage
        Another frame (an ENU ``map`` path would be steered mirrored), too many waypoints, a
        non-finite or absurd coordinate, or a waypoint's own frame differing from the path's.
        The route's geometry (legs, turns) is track control's to check.
    """
    frame = msg.header.frame_id
    if frame not in frames:
        raise InvalidMessage(f"route frame_id must be one of {', '.join(repr(f) for f in frames)} (x north, y east, m), "
                             f"found {short(frame)}")
    if len(msg.poses) > MAX_WAYPOINTS:
        raise InvalidMessage(f"route must have at most {MAX_WAYPOINTS} waypoints, found {len(msg.poses)}")
    out = []
    for i, pose in enumerate(msg.poses):
        if pose.header.frame_id not in ("", frame):
            raise InvalidMessage(f"route waypoint {i}: frame_id {short(pose.header.frame_id)} differs from the path's {short(frame)}")
        north, east = float(pose.pose.position.x), float(pose.pose.position.y)
        if not (math.isfinite(north) and math.isfinite(east) and abs(north) <= MAX_WAYPOINT_M and abs(east) <= MAX_WAYPOINT_M):
            raise InvalidMessage(f"route waypoint {i} must be finite and within +/-{MAX_WAYPOINT_M:g} m, found ({north!r}, {east!r})")
        out.append((north, east))
    return out


def route_joints(waypoints: Sequence[Sequence[float]]) -> tuple[tuple[str, ...], tuple[float, ...]]:
    """The names and positions of a route as a signed JointState carries it (``/nmea/route``): ``wp<i>_north``, ``wp<i>_east`` [m]."""
    names = tuple(f"wp{i}_{axis}" for i in range(len(waypoints)) for axis in ("north", "east"))
    return names, tuple(float(v) for w in waypoints for v in w)


def read_route_joints(joints: dict[str, tuple[float, float]]) -> list[tuple[float, float]]:
    """(north, east) waypoints [m] of a route JointState's joints (:func:`route_joints`), validated.

    Raises
    ------
    InvalidMessage
        Names other than ``wp0_north, wp0_east, wp1_north, ...`` in that order, fewer than 2 waypoints, or a
        coordinate beyond +/-``MAX_WAYPOINT_M``.
    """
    n = len(joints) // 2
    names, _ = route_joints([(0.0, 0.0)] * n)
    if n < 2 or tuple(joints) != names:
        raise InvalidMessage(f"route joints must be {', '.join(route_joints([(0.0, 0.0)] * 2)[0])}, ... (2 or more waypoints), "
                             f"found {short(list(joints))}")
    values = [joints[name][0] for name in names]
    if any(abs(v) > MAX_WAYPOINT_M for v in values):
        raise InvalidMessage(f"route waypoints must be within +/-{MAX_WAYPOINT_M:g} m, found {short(values)}")
    return list(zip(values[0::2], values[1::2]))
