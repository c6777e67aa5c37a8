"""The hand-written CDR of the hot-path messages against rclpy's serializer and rosbags' deserializer."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from ship_msgs import cdr
from ship_msgs import convert as C

CASES = [
    (0, "", [], [], []),
    (1_500_000_000, "g1/base_link_frd", ["yaw", "rudder"], [0.1, -0.2], [0.3, 0.4]),
    (123_456_789_012, "a", ["sway", "roll", "yaw", "fin", "pod"], [1.0, 2.0, 3.0, 4.0, 5.0], []),
    (7, "odd_length_frame", ["rudder"], [0.3], []),
]


@pytest.mark.parametrize("ns, frame, names, position, velocity", CASES)
def test_joint_state_bytes_deserialize_to_the_message(ns, frame, names, position, velocity):
    data = cdr.encode_joint_state(ns, frame, names, position, velocity)
    msg = deserialize_message(data, JointState)
    assert C.stamp_ns(msg.header.stamp) == ns and msg.header.frame_id == frame
    assert list(msg.name) == names and list(msg.position) == position and list(msg.velocity) == velocity


@pytest.mark.parametrize("ns, frame, names, position, velocity", CASES)
def test_rclpy_bytes_decode_to_the_fields(ns, frame, names, position, velocity):
    data = serialize_message(C.joint_state(ns, names, position, velocity, frame=frame))
    sec, nanosec, f, n, p, v = cdr.decode_joint_state(data)
    assert (sec * 1_000_000_000 + nanosec, f, list(n), list(p), list(v)) == (ns, frame, names, position, velocity)


def test_rosbags_reads_the_bytes():
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    data = cdr.encode_joint_state(2_000_000_001, "g/base_link_frd", ["yaw", "roll"], [0.5, 0.25], [1.0, 2.0])
    msg = store.deserialize_cdr(data, "sensor_msgs/msg/JointState")
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id, list(msg.name)) == (2, 1, "g/base_link_frd", ["yaw", "roll"])
    np.testing.assert_array_equal(msg.velocity, [1.0, 2.0])
    assert store.deserialize_cdr(cdr.encode_float64(-2.5), "std_msgs/msg/Float64").data == -2.5
    assert store.deserialize_cdr(cdr.encode_clock(3_000_000_004), "rosgraph_msgs/msg/Clock").clock.nanosec == 4


def test_clock_and_float64_equal_rclpy_bytes():
    assert cdr.encode_clock(1_500_000_000) == serialize_message(Clock(clock=C.stamp(1_500_000_000)))
    assert cdr.encode_float64(math.pi) == serialize_message(Float64(data=math.pi))
    assert cdr.decode_float64(serialize_message(Float64(data=-1e300))) == -1e300
    assert cdr.header(cdr.encode_clock(42)) == (0, 42, "")


@pytest.mark.parametrize("cut", [3, 5, 12, 20, 40])
def test_truncated_bytes_are_refused_not_misread(cut):
    data = cdr.encode_joint_state(1, "frame", ["yaw", "rudder"], [0.1, 0.2], [0.3, 0.4])
    with pytest.raises(cdr.CdrError):
        cdr.decode_joint_state(data[:cut])


def test_oversized_and_foreign_payloads_are_refused_unread():
    with pytest.raises(cdr.CdrError, match="refused unread"):
        cdr.decode_joint_state(b"\x00\x01\x00\x00" + b"\x00" * 10_000)
    with pytest.raises(cdr.CdrError, match="big-endian"):
        cdr.decode_joint_state(b"\x00\x00\x00\x00" + b"\x00" * 40)
    with pytest.raises(cdr.CdrError, match="not a little-endian CDR payload"):
        cdr.decode_float64(b"junk")
    many = b"\x00\x01\x00\x00" + b"\x00" * 8 + (1).to_bytes(4, "little") + b"\x00" * 4 + (10**6).to_bytes(4, "little")
    with pytest.raises(cdr.CdrError, match="1000000 entries"):
        cdr.decode_joint_state(many)


def test_the_sensor_messages_deserialize_to_their_fields():
    from geometry_msgs.msg import TwistWithCovarianceStamped
    from sensor_msgs.msg import Imu, NavSatFix

    imu = deserialize_message(cdr.encode_imu(2_500_000_000, "g/base_link_frd", (0.1, 0.2, 0.3, 0.9), range(9), (1.0, 2.0, 3.0),
                                             range(10, 19), (4.0, 5.0, 6.0), range(20, 29)), Imu)
    assert C.stamp_ns(imu.header.stamp) == 2_500_000_000 and imu.header.frame_id == "g/base_link_frd"
    assert (imu.orientation.x, imu.orientation.y, imu.orientation.z, imu.orientation.w) == (0.1, 0.2, 0.3, 0.9)
    assert list(imu.orientation_covariance) == list(range(9)) and list(imu.linear_acceleration_covariance) == list(range(20, 29))
    assert (imu.angular_velocity.z, imu.linear_acceleration.x) == (3.0, 4.0) and list(imu.angular_velocity_covariance) == list(range(10, 19))
    for frame in ("", "ab", "abc", "g/base_link_frd"):  # the status fields' alignment after strings of every length
        fix = deserialize_message(cdr.encode_nav_sat_fix(7, frame, -1, 1, 52.5, 3.9, math.nan, range(9), 2), NavSatFix)
        assert (fix.header.frame_id, fix.status.status, fix.status.service, fix.latitude, fix.longitude) == (frame, -1, 1, 52.5, 3.9)
        assert math.isnan(fix.altitude) and list(fix.position_covariance) == list(range(9)) and fix.position_covariance_type == 2
    tw = deserialize_message(cdr.encode_twist_with_covariance(9, "x", (1.0, 2.0, 3.0), (4.0, 5.0, 6.0), range(36)),
                             TwistWithCovarianceStamped)
    assert (tw.twist.twist.linear.y, tw.twist.twist.angular.z) == (2.0, 6.0) and list(tw.twist.covariance) == list(range(36))


def test_the_sensor_messages_are_rclpys_bytes_up_to_padding():
    """rclpy's serializer writes the same bytes where no padding lies between the fields (it leaves padding uninitialised)."""
    from geometry_msgs.msg import TwistWithCovarianceStamped

    msg = deserialize_message(cdr.encode_twist_with_covariance(9, "abc", (1.0, 2.0, 3.0), (4.0, 5.0, 6.0), range(36)),
                              TwistWithCovarianceStamped)
    assert serialize_message(msg) == cdr.encode_twist_with_covariance(9, "abc", (1.0, 2.0, 3.0), (4.0, 5.0, 6.0), range(36))
