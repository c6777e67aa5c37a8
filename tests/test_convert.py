"""Message <-> SI conversions: round trips, and rejection of everything that breaks the contract."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from ship_msgs.cdr import stamp_of
from ship_msgs import convert as C
from ship_msgs import topics as T


@pytest.mark.parametrize("ns", [0, 1, 999_999_999, 1_000_000_000, 123_456_789_012_345])
def test_stamp_round_trip(ns):
    assert C.stamp_ns(C.stamp(ns)) == ns
    assert C.stamp_ns(C.clock(ns).clock) == ns


def test_joint_state_round_trip_through_cdr():
    rng = np.random.default_rng(0)
    pos, vel = rng.normal(size=3), rng.normal(size=3)
    msg = C.joint_state(1_500_000_000, ["yaw", "roll", "rudder"], pos, vel)
    back = deserialize_message(serialize_message(msg), JointState)
    ns, joints = C.read_joint_state(back, required=("yaw",))
    assert ns == 1_500_000_000
    assert joints["roll"] == (pos[1], vel[1])
    assert stamp_of(serialize_message(msg)) == (1_500_000_000, T.BODY_FRAME)
    assert stamp_of(b"\x00\x01\x00\x00") == (None, "")  # too short to hold a header: no stamp


def test_raw_bytes_are_checked_as_the_message_objects_are():
    data = C.joint_state_bytes(2_000_000_000, T.graph_frame("g1"), ["yaw", "rudder"], [0.1, 0.2], [0.3, 0.4])
    assert C.parse_joint_state(data, required=("yaw",)) == (2_000_000_000, "g1/base_link_frd", {"yaw": (0.1, 0.3), "rudder": (0.2, 0.4)})
    assert C.parse_command(C.joint_state_bytes(7, "f", ["rudder"], [0.3]), ("rudder",)) == (7, "f", {"rudder": 0.3})
    with pytest.raises(C.InvalidMessage, match="non-finite"):
        C.parse_joint_state(C.joint_state_bytes(0, "f", ["yaw"], [float("nan")]))
    with pytest.raises(C.InvalidMessage, match="refused unread"):
        C.parse_joint_state(C.joint_state_bytes(0, "f", [f"j{i}" for i in range(1000)], [0.0] * 1000))
    with pytest.raises(C.InvalidMessage, match=r"more than the contract's 16"):
        C.parse_joint_state(C.joint_state_bytes(0, "f", [f"j{i}" for i in range(17)], [0.0] * 17))
    assert C.parse_float64(C.degrees_bytes(math.pi, wrap=True)) == pytest.approx(180.0)


@pytest.mark.parametrize("sec, nanosec", [(-1, 0), (0, 1_000_000_000), (-2_000_000_000, 5)])
def test_invalid_stamps_are_refused(sec, nanosec):
    msg = JointState(name=["yaw"], position=[0.0])
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    with pytest.raises(C.InvalidMessage, match="is not a valid sim time"):
        C.read_joint_state(msg)


def test_error_texts_stay_short_whatever_the_message():
    msg = JointState(name=["yaw"] * 3, position=[0.0] * 3)
    with pytest.raises(C.InvalidMessage) as err:
        C.read_joint_state(JointState(name=[f"joint_{i}" for i in range(12)], position=[1.0] * 13))
    assert len(str(err.value)) < 3 * C.MAX_TEXT
    with pytest.raises(C.InvalidMessage, match="duplicates"):
        C.read_joint_state(msg)


def test_command_round_trip_and_limits():
    msg = C.joint_state(7, ["rudder"], [0.3])
    assert C.read_command(msg, ("rudder",)) == (7, {"rudder": 0.3})
    with pytest.raises(C.InvalidMessage, match=r"unknown actuator\(s\) \['fin'\]"):
        C.read_command(C.joint_state(7, ["fin"], [0.1]), ("rudder",))
    with pytest.raises(C.InvalidMessage, match="beyond the absurdity limit"):
        C.read_command(C.joint_state(7, ["rudder"], [4.0]), ("rudder",), {"rudder": math.pi / 2})
    with pytest.raises(C.InvalidMessage, match="names no actuator"):
        C.read_command(JointState(), ("rudder",))


@pytest.mark.parametrize(
    "names, position, velocity, match",
    [
        (["yaw"], [float("nan")], [0.0], "non-finite"),
        (["yaw"], [0.0], [float("inf")], "non-finite"),
        (["yaw", "rudder"], [0.0], [], r"position has 1 values for 2 names"),
        (["yaw"], [0.0], [1.0, 2.0], r"velocity has 2 values for 1 names"),
        (["yaw", "yaw"], [0.0, 1.0], [], "duplicates"),
        (["rudder"], [0.0], [], r"lacks \['yaw'\]"),
    ],
)
def test_bad_joint_states(names, position, velocity, match):
    msg = JointState(name=names, position=position, velocity=velocity)
    with pytest.raises(C.InvalidMessage, match=match):
        C.read_joint_state(msg, required=("yaw",))


@pytest.mark.parametrize("deg, rad", [(0.0, 0.0), (30.0, math.radians(30)), (-20.0, math.radians(340)), (720.5, math.radians(0.5)), (360.0, 0.0)])
def test_course_setpoint_wraps_compass_degrees(deg, rad):
    assert C.read_course_setpoint(C.course_setpoint(deg)) == pytest.approx(rad, abs=1e-12)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), 1e308, -2e6])
def test_absurd_setpoints_are_rejected(bad):
    with pytest.raises(C.InvalidMessage, match="course setpoint must be a finite number of degrees within"):
        C.read_course_setpoint(Float64(data=bad))


def test_degrees_round_trip():
    assert C.read_degrees(C.degrees(0.25)) == pytest.approx(0.25)
    assert C.degrees(-0.1, wrap=True).data == pytest.approx(360 - math.degrees(0.1))


def test_every_contract_topic_has_an_importable_type_and_documented_units():
    for topic in T.TOPICS:
        assert topic.msg_class.__name__ == topic.type_name.split("/")[-1]
        assert topic.units and topic.rate
    assert T.by_name("/ship/state") is T.STATE
    with pytest.raises(KeyError, match="no topic '/nope'"):
        T.by_name("/nope")
