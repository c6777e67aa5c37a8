"""Conversions between the contract's messages and SI numbers, with validation.

The only module that builds or reads message fields: nodes call these and nothing else. Every
function that reads a message validates it and raises :class:`InvalidMessage` (a ``ValueError``)
naming the field and the value, so a node can log, reject and keep its last good state.

Two forms of each hot-path message: ROS message objects (tools, tests, replay) and CDR bytes
(:mod:`ship_msgs.cdr`; the nodes publish and subscribe raw). Both are checked by the same rules.
Error texts are cut to :data:`MAX_TEXT` characters: a message with huge arrays never makes huge
log lines.
"""

from __future__ import annotations

import math
from typing import Iterable, Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from ship_base.units import NS
from ship_msgs import cdr
from ship_msgs.auth import LinkKey
from ship_msgs.topics import BODY_FRAME, DIAGNOSTICS, MAX_JOINTS

DIAGNOSTICS_TOPIC = DIAGNOSTICS.name

#: Largest course setpoint magnitude accepted [deg]; beyond it a wrap is meaningless in practice.
MAX_COURSE_DEG = 1e6
#: Longest quoted value in an error text [characters].
MAX_TEXT = 120


class InvalidMessage(ValueError):
    """A message that breaks the topic contract (wrong names, non-finite or absurd values, bad stamp, too big)."""


class Unauthenticated(InvalidMessage):
    """A message on one of the graph's links without this run's tag (:mod:`ship_msgs.auth`): not the graph's own."""


def short(value: object) -> str:
    """``repr(value)`` cut to :data:`MAX_TEXT` characters."""
    text = repr(value)
    return text if len(text) <= MAX_TEXT else text[: MAX_TEXT - 3] + "..."


def stamp(ns: int) -> Time:
    """``builtin_interfaces/Time`` from integer nanoseconds of sim time."""
    sec, nanosec = divmod(int(ns), NS)
    return Time(sec=sec, nanosec=nanosec)


def stamp_ns(t: Time) -> int:
    """Integer nanoseconds from a ``builtin_interfaces/Time``."""
    return int(t.sec) * NS + int(t.nanosec)


def checked_stamp(sec: int, nanosec: int) -> int:
    """Nanoseconds of a stamp, which must be a valid non-negative sim time.

    Raises
    ------
    InvalidMessage
        Negative seconds or nanoseconds beyond a second.
    """
    if sec < 0 or not 0 <= nanosec < NS:
        raise InvalidMessage(f"stamp {{sec: {sec}, nanosec: {nanosec}}} is not a valid sim time (sec >= 0, 0 <= nanosec < 1e9)")
    return sec * NS + nanosec


def clock(ns: int) -> Clock:
    """``/clock`` message at ``ns`` nanoseconds of sim time."""
    return Clock(clock=stamp(ns))


def joint_state(ns: int, names: Sequence[str], position: Iterable[float], velocity: Iterable[float] | None = None,
                frame: str = BODY_FRAME) -> JointState:
    """A stamped ``sensor_msgs/JointState`` (SI values; ``velocity`` may be omitted for commands)."""
    msg = JointState()
    msg.header.stamp = stamp(ns)
    msg.header.frame_id = frame
    msg.name = list(names)
    msg.position = [float(v) for v in position]
    msg.velocity = [] if velocity is None else [float(v) for v in velocity]
    return msg


def joint_state_bytes(ns: int, frame: str, names: Sequence[str], position: Sequence[float], velocity: Sequence[float] = ()) -> bytes:
    """The same JointState as CDR bytes, for ``Publisher.publish`` (sequences of floats, numpy arrays included)."""
    return cdr.encode_joint_state(ns, frame, names, position, velocity)


def signed_joint_state(key: LinkKey, topic: str, ns: int, frame: str, names: Sequence[str], position: Sequence[float],
                       velocity: Sequence[float] = ()) -> bytes:
    """:func:`joint_state_bytes` with the link's tag in ``effort``: a message of the graph's own on ``topic``."""
    head = cdr.joint_state_head(ns, frame, names, position, velocity)
    return cdr.with_effort(head, key.tag(topic, bytes(head)))


def signed_again(key: LinkKey, topic: str, data: bytes) -> bytes:
    """A logged JointState of a signed ``topic`` (its tag taken off) signed with ``key``: a replay into nodes that hold it.

    Raises
    ------
    InvalidMessage
        Not a bounded JointState.
    """
    head = _decoded(data, None, topic)[-1]
    return cdr.with_effort(bytes(data[:head]), key.tag(topic, bytes(data[:head])))


def _decoded(data: bytes, key: LinkKey | None, topic: str) -> tuple:
    try:
        sec, nanosec, frame, names, position, velocity, head, effort = cdr.decode_tagged_joint_state(data)
    except cdr.CdrError as exc:  # the graph's own messages always decode: on a signed link, bytes that do not are a stranger's
        raise (Unauthenticated if key is not None else InvalidMessage)(str(exc)) from None
    if key is not None and not key.verify(topic, bytes(data[:head]), effort):
        raise Unauthenticated(f"{topic}: no valid tag of this graph ({'none' if not effort else f'{len(effort)} effort values'}); "
                              f"stamp {sec}.{nanosec:09d}, frame_id {short(frame)}: a copy, not the graph's own")
    return sec, nanosec, frame, names, position, velocity, head


def untagged(data: bytes, key: LinkKey, topic: str) -> bytes | None:
    """A JointState of the graph's own on ``topic`` with its tag taken off (what the log keeps), or None if it is not one.

    The log then repeats to the bit from run to run whatever the run's key, and holds no tag.
    """
    try:
        head = _decoded(data, key, topic)[-1]
    except InvalidMessage:
        return None
    return cdr.with_effort(bytes(data[:head]))


def _joints(names: Sequence[str], position: Sequence[float], velocity: Sequence[float],
            required: Sequence[str]) -> dict[str, tuple[float, float]]:
    """``{name: (position, velocity)}`` of a JointState's arrays, validated (velocity NaN where none is given).

    Plain Python on purpose: this runs on every message of the lockstep hot path, where numpy's
    per-call overhead dominated (measured 4x).
    """
    n = len(names)
    if n > MAX_JOINTS or len(position) > MAX_JOINTS or len(velocity) > MAX_JOINTS:
        raise InvalidMessage(f"JointState has {max(n, len(position), len(velocity))} entries, more than the contract's {MAX_JOINTS}")
    if len(set(names)) != n:
        raise InvalidMessage(f"JointState.name has duplicates: {short(list(names))}")
    if len(position) != n:
        raise InvalidMessage(f"JointState.position has {len(position)} values for {n} names {short(list(names))}")
    if len(velocity) not in (0, n):
        raise InvalidMessage(f"JointState.velocity has {len(velocity)} values for {n} names {short(list(names))}")
    if not (all(map(math.isfinite, position)) and all(map(math.isfinite, velocity))):
        raise InvalidMessage(f"JointState has non-finite values: position={short(list(position))}, velocity={short(list(velocity))}")
    missing = [r for r in required if r not in names]
    if missing:
        raise InvalidMessage(f"JointState lacks {missing}; found names {short(list(names))}")
    if not velocity:
        velocity = (math.nan,) * n
    return dict(zip(names, zip(position, velocity)))


def read_joint_state(msg: JointState, required: Sequence[str] = ()) -> tuple[int, dict[str, tuple[float, float]]]:
    """Stamp [ns] and ``{name: (position, velocity)}`` of a JointState message, validated.

    Raises
    ------
    InvalidMessage
        Array lengths disagree with ``name``, duplicate names, a required name is missing, a value
        is not finite, or the stamp is not a valid sim time.
    """
    ns = checked_stamp(int(msg.header.stamp.sec), int(msg.header.stamp.nanosec))
    return ns, _joints(list(msg.name), [float(v) for v in msg.position], [float(v) for v in msg.velocity], required)


def parse_joint_state(data: bytes, required: Sequence[str] = (), key: LinkKey | None = None,
                      topic: str = "") -> tuple[int, str, dict[str, tuple[float, float]]]:
    """Stamp [ns], ``frame_id`` and joints of a JointState's CDR bytes, validated as :func:`read_joint_state`.

    With ``key``, the message must carry the graph's tag for ``topic`` (checked before its contents).

    Raises
    ------
    Unauthenticated
        ``key`` given and the tag is missing or wrong.
    InvalidMessage
        Also for bytes that are not a bounded JointState (refused before they are parsed).
    """
    sec, nanosec, frame, names, position, velocity, _ = _decoded(data, key, topic)
    return checked_stamp(sec, nanosec), frame, _joints(names, position, velocity, required)


def parse_course(data: bytes, key: LinkKey, topic: str) -> tuple[int, float]:
    """Stamp [ns] and course [rad, 0..2 pi) of an order on a signed ``topic`` (``name: [course]``), validated.

    Raises
    ------
    Unauthenticated
        Without the graph's tag for ``topic``.
    InvalidMessage
        Not a JointState with a ``course``, or a course outside 0..2 pi.
    """
    ns, _, joints = parse_joint_state(data, required=("course",), key=key, topic=topic)
    course = joints["course"][0]
    if not 0.0 <= course < 2 * math.pi:
        raise InvalidMessage(f"{topic}: course {course!r} rad is not within 0..2 pi")
    return ns, course


def _command(joints: dict[str, tuple[float, float]], allowed: Sequence[str], limits: dict[str, float] | None) -> dict[str, float]:
    if not joints:
        raise InvalidMessage("command JointState names no actuator")
    unknown = sorted(set(joints) - set(allowed))
    if unknown:
        raise InvalidMessage(f"command names unknown actuator(s) {short(unknown)}; expected some of {list(allowed)}")
    out = {k: pv[0] for k, pv in joints.items()}
    for k, v in out.items():
        limit = (limits or {}).get(k)
        if limit is not None and abs(v) > limit:
            raise InvalidMessage(f"command {k}={v!r} rad is beyond the absurdity limit of {limit:g} rad")
    return out


def read_command(msg: JointState, allowed: Sequence[str], limits: dict[str, float] | None = None) -> tuple[int, dict[str, float]]:
    """Stamp [ns] and ``{actuator: commanded angle [rad]}`` from a command JointState.

    Parameters
    ----------
    msg : JointState
    allowed : sequence of str
        Actuator names the receiver accepts.
    limits : dict, optional
        ``{name: max |value|}`` beyond which a command is absurd (not merely saturating), e.g.
        pi/2 rad for a rudder.

    Raises
    ------
    InvalidMessage
        Unknown actuator name, empty command, or a value non-finite or beyond its limit.
    """
    ns, joints = read_joint_state(msg)
    return ns, _command(joints, allowed, limits)


def parse_command(data: bytes, allowed: Sequence[str], limits: dict[str, float] | None = None, key: LinkKey | None = None,
                  topic: str = "") -> tuple[int, str, dict[str, float]]:
    """:func:`read_command` on CDR bytes (tagged for ``topic`` with ``key``, if given); also returns the ``frame_id``."""
    ns, frame, joints = parse_joint_state(data, key=key, topic=topic)
    return ns, frame, _command(joints, allowed, limits)


def course_setpoint(course_deg: float) -> Float64:
    """``/bridge/course_setpoint`` message (human edge: compass degrees)."""
    return Float64(data=float(course_deg))


def course_from_degrees(deg: float) -> float:
    """Course setpoint in radians [0, 2 pi) from compass degrees; any finite value within +/-1e6 wraps.

    Raises
    ------
    InvalidMessage
        NaN, infinite, or beyond +/-``MAX_COURSE_DEG`` (e.g. 1e308: its wrap would be noise).
    """
    if not math.isfinite(deg) or abs(deg) > MAX_COURSE_DEG:
        raise InvalidMessage(f"course setpoint must be a finite number of degrees within +/-{MAX_COURSE_DEG:g}, found {deg!r}")
    return math.radians(deg % 360.0) % (2.0 * math.pi)


def read_course_setpoint(msg: Float64) -> float:
    """:func:`course_from_degrees` of a setpoint message."""
    return course_from_degrees(float(msg.data))


def parse_float64(data: bytes) -> float:
    """The value of a ``std_msgs/Float64``'s CDR bytes.

    Raises
    ------
    InvalidMessage
        Not a Float64 payload.
    """
    try:
        return cdr.decode_float64(data)
    except cdr.CdrError as exc:
        raise InvalidMessage(str(exc)) from None


def scalar(value: float) -> Float64:
    """A Float64 in SI units (e.g. the wave elevation in m)."""
    return Float64(data=float(value))


def degrees(value_rad: float, wrap: bool = False) -> Float64:
    """Human-edge Float64 in degrees; ``wrap`` maps a heading to compass 0..360."""
    deg = math.degrees(value_rad)
    return Float64(data=deg % 360.0 if wrap else deg)


def degrees_bytes(value_rad: float, wrap: bool = False) -> bytes:
    """:func:`degrees` as CDR bytes."""
    deg = math.degrees(value_rad)
    return cdr.encode_float64(deg % 360.0 if wrap else deg)


def read_degrees(msg: Float64) -> float:
    """Radians from a human-edge Float64 in degrees (no wrapping)."""
    return math.radians(float(msg.data))


def diagnostics(ns: int, alarms: Iterable, frame: str = "") -> DiagnosticArray:
    """``/diagnostics`` message from :class:`ship_base.alarms.Alarm` objects, stamped in sim time."""
    msg = DiagnosticArray()
    msg.header.stamp = stamp(ns)
    msg.header.frame_id = frame
    msg.status = [
        DiagnosticStatus(level=bytes([int(a.level)]), name=a.name, message=a.message, hardware_id="ship-bridge",
                         values=[KeyValue(key=k, value=v) for k, v in a.values])
        for a in alarms
    ]
    return msg


#: The key of the ``KeyValue`` that carries a ``/diagnostics`` message's tag (hex), the last of its last status.
TAG_KEY = "ship_bridge_tag"


def _statuses(alarms: Iterable) -> list[tuple[int, str, str, str, list[tuple[str, str]]]]:
    return [(int(a.level), a.name, a.message, "ship-bridge", [(k, v) for k, v in a.values]) for a in alarms]


def signed_diagnostics(key: LinkKey, ns: int, alarms: Iterable, frame: str = "") -> bytes:
    """:func:`diagnostics` as CDR bytes signed with ``key``: the tag over its bytes without it, as a last KeyValue.

    ``alarms`` must not be empty (a node publishes only the alarms due).
    """
    statuses = _statuses(alarms)
    tag = key.digest(DIAGNOSTICS_TOPIC, cdr.encode_diagnostics(ns, frame, statuses)).hex()
    statuses[-1][4].append((TAG_KEY, tag))
    return cdr.encode_diagnostics(ns, frame, statuses)


def untagged_diagnostics(data: bytes, key: LinkKey) -> bytes | None:
    """A ``/diagnostics`` message of the graph's own with its tag taken off (CDR), or None if it is not one."""
    import hmac

    from rclpy.serialization import deserialize_message

    try:
        msg = deserialize_message(bytes(data), DiagnosticArray)
    except Exception:  # noqa: BLE001 - any failure of the C deserialiser: not a message of the graph's
        return None
    statuses = [(_level(s), s.name, s.message, s.hardware_id, [(v.key, v.value) for v in s.values]) for s in msg.status]
    if not statuses or not statuses[-1][4] or statuses[-1][4][-1][0] != TAG_KEY:
        return None
    tag = statuses[-1][4].pop()[1]
    plain = cdr.encode_diagnostics(stamp_ns(msg.header.stamp), msg.header.frame_id, statuses)
    return plain if hmac.compare_digest(tag, key.digest(DIAGNOSTICS_TOPIC, plain).hex()) else None


def untag(topic_name: str, data: bytes, key: LinkKey) -> bytes | None:
    """A signed message of the graph's own on ``topic_name``, its tag taken off; None if it is not one."""
    return untagged_diagnostics(data, key) if topic_name == DIAGNOSTICS_TOPIC else untagged(data, key, topic_name)


def read_diagnostics(msg: DiagnosticArray) -> list[tuple[str, int, str]]:
    """``[(name, level, message)]`` of a ``/diagnostics`` message."""
    return [(s.name, _level(s), s.message) for s in msg.status]


def _level(status: DiagnosticStatus) -> int:
    """A status's level as an int (rclpy gives the ``byte`` field as bytes)."""
    return status.level[0] if isinstance(status.level, (bytes, bytearray)) else int(status.level)
