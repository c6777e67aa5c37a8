"""CDR bytes from rosbags, a serializer independent of the project's (:mod:`ship_msgs.cdr`) and of rclpy's.

rclpy's ``serialize_message`` appends 8 stray bytes to a JointState (76 bytes where the wire and a raw
subscription carry 68; measured here), which strict readers refuse.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from rosbags.typesys import Stores, get_typestore

from ship_base.units import NS
from ship_msgs import topics as T

STORE = get_typestore(Stores.ROS2_JAZZY)


def _stamp(ns: int):
    return STORE.types["builtin_interfaces/msg/Time"](sec=ns // NS, nanosec=ns % NS)


def clock(ns: int) -> bytes:
    """``rosgraph_msgs/msg/Clock`` at ``ns`` [sim ns]."""
    return bytes(STORE.serialize_cdr(STORE.types[T.CLOCK.type_name](clock=_stamp(ns)), T.CLOCK.type_name))


def joint_state(ns: int, names: Sequence[str], position: Sequence[float], velocity: Sequence[float], effort: Sequence[float] = (),
                frame_id: str = T.BODY_FRAME) -> bytes:
    """``sensor_msgs/msg/JointState`` stamped ``ns`` [sim ns]."""
    msg = STORE.types[T.STATE.type_name](header=STORE.types["std_msgs/msg/Header"](stamp=_stamp(ns), frame_id=frame_id), name=list(names),
                                         position=np.asarray(position, float), velocity=np.asarray(velocity, float),
                                         effort=np.asarray(effort, float))
    return bytes(STORE.serialize_cdr(msg, T.STATE.type_name))


def float64(value: float) -> bytes:
    """``std_msgs/msg/Float64``."""
    return bytes(STORE.serialize_cdr(STORE.types["std_msgs/msg/Float64"](data=value), "std_msgs/msg/Float64"))
