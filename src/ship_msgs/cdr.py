"""CDR (XCDR1, little endian) of the hot-path messages, on plain bytes: JointState, Clock, Float64.

Every lockstep step moves a state and one command per controller through DDS; rclpy's own
(de)serialisation into message objects cost about 11 us per message here, these functions about
2 us (``scripts/bench_graph.py`` prints the split). Nodes publish the bytes with
``Publisher.publish(bytes)`` and subscribe with ``raw=True``, so every message is bounded before
it is parsed: a payload longer than :data:`ship_msgs.topics.MAX_JOINT_STATE_BYTES` or a sequence
longer than :data:`ship_msgs.topics.MAX_JOINTS` is refused unread (:class:`CdrError`).

The layout is OMG CDR as rmw_fastrtps writes it: a 4-byte encapsulation header (``00 01 00 00``,
little endian), then each field aligned to its size relative to the end of that header; strings
are a uint32 length that counts a trailing NUL, sequences a uint32 count. ``tests/test_cdr.py``
checks every function against rclpy's serializer and rosbags' deserializer.
"""

from __future__ import annotations

import struct
from typing import Optional, Sequence

from ship_base.units import NS
from ship_msgs.topics import MAX_JOINT_STATE_BYTES, MAX_JOINTS

_LE = b"\x00\x01\x00\x00"  # CDR_LE encapsulation
_BE = b"\x00\x00\x00\x00"  # CDR_BE
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")


class CdrError(ValueError):
    """Bytes that are not a well-formed, bounded message of the expected type."""


def _pad(n: int, align: int) -> int:
    """Padding after ``n`` payload bytes (counted from the end of the encapsulation header) to ``align``."""
    return -n % align


def _put_string(out: bytearray, text: str) -> None:
    out += b"\x00" * _pad(len(out) - 4, 4)
    data = text.encode()
    out += _U32.pack(len(data) + 1)
    out += data
    out += b"\x00"


def _put_doubles(out: bytearray, values: Sequence[float]) -> None:
    out += b"\x00" * _pad(len(out) - 4, 4)
    n = len(values)
    out += _U32.pack(n)
    if n:
        out += b"\x00" * _pad(len(out) - 4, 8)
        out += struct.pack(f"<{n}d", *values)


def _header(ns: int, frame_id: str) -> bytearray:
    """The encapsulation and a ``std_msgs/Header`` stamped ``ns`` [sim ns]."""
    out = bytearray(_LE)
    out += _TIME.pack(*divmod(int(ns), NS))
    _put_string(out, frame_id)
    return out


def _header_and_count(ns: int, frame_id: str, n: int) -> bytearray:
    """A ``std_msgs/Header`` stamped ``ns`` [sim ns] and the count of the sequence that follows it (JointState's names,
    DiagnosticArray's statuses)."""
    out = _header(ns, frame_id)
    out += b"\x00" * _pad(len(out) - 4, 4)
    out += _U32.pack(n)
    return out


def joint_state_head(ns: int, frame_id: str, names: Sequence[str], position: Sequence[float],
                     velocity: Sequence[float] = ()) -> bytearray:
    """A ``sensor_msgs/msg/JointState``'s CDR bytes up to its last field, ``effort``: what a link's tag signs."""
    out = _header_and_count(ns, frame_id, len(names))
    for name in names:
        _put_string(out, name)
    _put_doubles(out, position)
    _put_doubles(out, velocity)
    return out


def with_effort(head: bytes, effort: Sequence[float] = ()) -> bytes:
    """The whole JointState: :func:`joint_state_head` and its ``effort`` (a link's tag, or none)."""
    out = bytearray(head)
    _put_doubles(out, effort)
    return bytes(out)


def encode_joint_state(ns: int, frame_id: str, names: Sequence[str], position: Sequence[float],
                       velocity: Sequence[float] = (), effort: Sequence[float] = ()) -> bytes:
    """``sensor_msgs/msg/JointState`` stamped ``ns`` [sim ns] as CDR bytes."""
    return with_effort(joint_state_head(ns, frame_id, names, position, velocity), effort)


class _Reader:
    """Bounded cursor over one CDR payload."""

    __slots__ = ("data", "pos", "end")

    def __init__(self, data: bytes, what: str, limit: int):
        if len(data) > limit:
            raise CdrError(f"{what}: {len(data)} bytes, more than the contract's {limit}; refused unread")
        if len(data) < 4 or data[:4] not in (_LE, _BE):
            raise CdrError(f"{what}: not a little-endian CDR payload (header {bytes(data[:4]).hex() or 'missing'})")
        if data[:4] == _BE:
            raise CdrError(f"{what}: big-endian CDR is not supported")
        self.data, self.pos, self.end = data, 4, len(data)

    def _align(self, n: int) -> None:
        self.pos += _pad(self.pos - 4, n)

    def _need(self, n: int) -> None:
        if self.pos + n > self.end:
            raise CdrError(f"payload ends at byte {self.end}, {n} more needed at byte {self.pos}")

    def u32(self) -> int:
        self._align(4)
        self._need(4)
        (v,) = _U32.unpack_from(self.data, self.pos)
        self.pos += 4
        return v

    def time(self) -> tuple[int, int]:
        self._align(4)
        self._need(8)
        sec, nanosec = _TIME.unpack_from(self.data, self.pos)
        self.pos += 8
        return sec, nanosec

    def string(self) -> str:
        n = self.u32()
        if n == 0:
            raise CdrError(f"string of length 0 at byte {self.pos} (a CDR string counts its NUL)")
        self._need(n)
        raw = self.data[self.pos:self.pos + n - 1]
        self.pos += n
        try:
            return bytes(raw).decode()
        except UnicodeDecodeError:
            raise CdrError(f"string at byte {self.pos - n} is not UTF-8") from None

    def count(self, what: str) -> int:
        n = self.u32()
        if n > MAX_JOINTS:
            raise CdrError(f"{what} has {n} entries, more than the contract's {MAX_JOINTS}; refused")
        return n

    def doubles(self, what: str) -> tuple[float, ...]:
        n = self.count(what)
        if not n:
            return ()
        self._align(8)
        self._need(8 * n)
        values = struct.unpack_from(f"<{n}d", self.data, self.pos)
        self.pos += 8 * n
        return values


def decode_joint_state(data: bytes) -> tuple[int, int, str, tuple[str, ...], tuple[float, ...], tuple[float, ...]]:
    """``(sec, nanosec, frame_id, names, position, velocity)`` of a JointState's CDR bytes (effort is not read).

    Raises
    ------
    CdrError
        Too long, truncated, a sequence beyond :data:`~ship_msgs.topics.MAX_JOINTS`, or not CDR.
    """
    return decode_tagged_joint_state(data)[:6]


def decode_tagged_joint_state(data: bytes) -> tuple[int, int, str, tuple[str, ...], tuple[float, ...], tuple[float, ...], int,
                                                     tuple[float, ...]]:
    """:func:`decode_joint_state` and ``(head length, effort)``: ``data[:head length]`` is what a link's tag signs.

    A payload that ends before ``effort`` (not what rmw writes, but harmless) has no efforts.
    """
    r = _Reader(data, "JointState", MAX_JOINT_STATE_BYTES)
    sec, nanosec = r.time()
    frame = r.string()
    names = tuple(r.string() for _ in range(r.count("JointState.name")))
    position = r.doubles("JointState.position")
    velocity = r.doubles("JointState.velocity")
    head = r.pos
    effort = r.doubles("JointState.effort") if r.pos + 4 <= r.end else ()
    return sec, nanosec, frame, names, position, velocity, head, effort


def header(data: bytes) -> tuple[int, int, str]:
    """``(sec, nanosec, frame_id)`` of a message whose CDR starts with a ``std_msgs/Header`` (any length)."""
    r = _Reader(data, "header", len(data))
    sec, nanosec = r.time()
    if r.pos + 4 > r.end:  # rosgraph_msgs/Clock: the time alone
        return sec, nanosec, ""
    return sec, nanosec, r.string()


def stamp_of(data: bytes) -> tuple[Optional[int], str]:
    """``(stamp [ns] or None, frame_id)`` of a payload that starts with a header; None for bytes that do not, or a
    stamp that is no valid sim time."""
    try:
        sec, nanosec, frame = header(data)
    except CdrError:
        return None, ""
    return (sec * NS + nanosec if sec >= 0 and 0 <= nanosec < NS else None), frame


_ZERO_COVARIANCE = struct.pack("<36d", *([0.0] * 36))


def encode_odometry(ns: int, frame_id: str, child_frame_id: str, position: Sequence[float], orientation: Sequence[float],
                    linear: Sequence[float], angular: Sequence[float]) -> bytes:
    """``nav_msgs/msg/Odometry`` stamped ``ns`` [sim ns] as CDR bytes, covariances zero.

    ``position`` (x, y, z), ``orientation`` (x, y, z, w), ``linear`` and ``angular`` (x, y, z):
    fixed-size arrays of doubles, which CDR writes without a length.
    """
    out = _header(ns, frame_id)
    _put_string(out, child_frame_id)
    out += b"\x00" * _pad(len(out) - 4, 8)
    out += struct.pack("<7d", *position, *orientation)
    out += _ZERO_COVARIANCE
    out += struct.pack("<6d", *linear, *angular)
    out += _ZERO_COVARIANCE
    return bytes(out)


def _stamped(ns: int, frame_id: str) -> bytearray:
    """A ``std_msgs/Header`` stamped ``ns`` [sim ns], padded to the doubles that follow it."""
    out = _header(ns, frame_id)
    out += b"\x00" * _pad(len(out) - 4, 8)
    return out


def encode_imu(ns: int, frame_id: str, orientation: Sequence[float], orientation_covariance: Sequence[float],
               angular_velocity: Sequence[float], angular_velocity_covariance: Sequence[float],
               linear_acceleration: Sequence[float], linear_acceleration_covariance: Sequence[float]) -> bytes:
    """``sensor_msgs/msg/Imu`` stamped ``ns`` [sim ns]: quaternion (x, y, z, w), vectors (x, y, z), 3x3 covariances row-major."""
    out = _stamped(ns, frame_id)
    out += struct.pack("<4d9d3d9d3d9d", *orientation, *orientation_covariance, *angular_velocity, *angular_velocity_covariance,
                       *linear_acceleration, *linear_acceleration_covariance)
    return bytes(out)


def encode_nav_sat_fix(ns: int, frame_id: str, status: int, service: int, latitude: float, longitude: float, altitude: float,
                       position_covariance: Sequence[float], covariance_type: int) -> bytes:
    """``sensor_msgs/msg/NavSatFix`` stamped ``ns`` [sim ns]: status (int8) and service (uint16), the position [deg, m],
    its 3x3 covariance (ENU, row-major) and covariance type (uint8)."""
    out = _header(ns, frame_id)
    out += struct.pack("<b", status)
    out += b"\x00" * _pad(len(out) - 4, 2)
    out += struct.pack("<H", service)
    out += b"\x00" * _pad(len(out) - 4, 8)
    out += struct.pack("<3d9dB", latitude, longitude, altitude, *position_covariance, covariance_type)
    return bytes(out)


def encode_twist_with_covariance(ns: int, frame_id: str, linear: Sequence[float], angular: Sequence[float],
                                 covariance: Sequence[float]) -> bytes:
    """``geometry_msgs/msg/TwistWithCovarianceStamped`` stamped ``ns`` [sim ns]: vectors (x, y, z), 6x6 covariance row-major."""
    out = _stamped(ns, frame_id)
    out += struct.pack("<3d3d36d", *linear, *angular, *covariance)
    return bytes(out)


def encode_diagnostics(ns: int, frame_id: str, statuses: Sequence[tuple[int, str, str, str, Sequence[tuple[str, str]]]]) -> bytes:
    """``diagnostic_msgs/msg/DiagnosticArray`` stamped ``ns`` [sim ns] as CDR bytes, its padding zero.

    ``statuses``: ``(level, name, message, hardware_id, [(key, value)])`` each. rclpy's own serializer
    leaves the padding after a string uninitialised (two serializations of one message differ):
    these bytes are the same for the same message, so a tag over them can be checked, and a log repeats.
    """
    out = _header_and_count(ns, frame_id, len(statuses))
    for level, name, message, hardware_id, values in statuses:
        out += bytes([level])
        for text in (name, message, hardware_id):
            _put_string(out, text)
        out += b"\x00" * _pad(len(out) - 4, 4)
        out += _U32.pack(len(values))
        for key, value in values:
            _put_string(out, key)
            _put_string(out, value)
    return bytes(out)


def encode_clock(ns: int) -> bytes:
    """``rosgraph_msgs/msg/Clock`` at ``ns`` [sim ns]."""
    return _LE + _TIME.pack(*divmod(int(ns), NS))


def encode_float64(value: float) -> bytes:
    """``std_msgs/msg/Float64``."""
    return _LE + struct.pack("<d", float(value))


def decode_float64(data: bytes) -> float:
    """The value of a ``std_msgs/msg/Float64``."""
    r = _Reader(data, "Float64", 64)
    r._align(8)
    r._need(8)
    return struct.unpack_from("<d", r.data, r.pos)[0]
