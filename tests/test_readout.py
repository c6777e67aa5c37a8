"""The sensors node's core (ship_sensors.readout) and the standard messages it fills (ship_msgs.convert), ROS-free."""

from __future__ import annotations

import math

import pytest
from rclpy.serialization import deserialize_message

from ship_sensors.readout import CHANNELS, SensorsCore, error_variances
from ship_sensors.suite import IDEAL, load_suite
from ship_msgs import navigation

DT_NS = 100_000_000
JOINTS = {"yaw": (6.28, -0.001), "rudder": (0.05, 0.0), "north": (10.0, 3.0), "east": (-4.0, 4.0)}


def test_ideal_instruments_give_the_state_every_period():
    core = SensorsCore(IDEAL, 0.1, seed=1, surge=7.0, indicators=("rudder",))
    got = core.state(0, JOINTS).channels
    assert got == {"heading": 6.28, "rate_of_turn": -0.001, "roll": 0.0, "roll_rate": 0.0, "north": 10.0, "east": -4.0,
                   "course_over_ground": math.atan2(4.0, 3.0), "speed_over_ground": 5.0, "speed_through_water": 7.0, "rudder": 0.05}


def test_a_channel_is_named_only_when_its_sensor_gave_a_new_value():
    core = SensorsCore(load_suite("ore_carrier"), 0.1, seed=3, surge=7.0, indicators=("rudder",))
    readouts = [core.state(k * DT_NS, JOINTS) for k in range(25)]
    # compass and rate sensor 0.1 s late, GNSS 0.2 s; the MRU and the speed log without latency
    assert set(readouts[0].channels) == {"roll", "roll_rate", "speed_through_water", "rudder"}
    fixes = [k for k, r in enumerate(readouts) if "north" in r.channels]
    assert fixes == [k for k, r in enumerate(readouts) if r.gnss_fresh] and len(fixes) in (2, 3)  # once a second (1 % dropouts)
    assert all("rudder" in r.channels and 0.0 <= r.held["heading"] < 2 * math.pi for r in readouts[1:])


def test_the_sensors_clocks_follow_sim_time_through_a_missed_state_and_refuse_an_old_one():
    suite = load_suite("cruise_ship")
    a, b = SensorsCore(suite, 0.1, 5, 11.8), SensorsCore(suite, 0.1, 5, 11.8)
    for k in range(12):
        ra = a.state(k * DT_NS, JOINTS)
    b.state(0, JOINTS)
    rb = b.state(11 * DT_NS, JOINTS)  # ten states missed
    assert rb.held == ra.held
    assert b.state(11 * DT_NS, JOINTS) is None and b.state(5 * DT_NS, JOINTS) is None


def test_the_covariances_are_the_configured_errors():
    suite = load_suite("ore_carrier")
    var = error_variances(suite)
    assert set(var) == set(CHANNELS)
    e = suite.heading.heading.errors()
    assert var["heading"] == pytest.approx(math.radians(0.3) ** 2 + math.radians(0.05) ** 2 + math.radians(0.2) ** 2
                                           + math.radians(0.1) ** 2 / 12) == e.bias**2 + e.std**2


def test_the_standard_messages_carry_the_conventions():
    from geometry_msgs.msg import TwistWithCovarianceStamped
    from sensor_msgs.msg import Imu

    var = {"heading": 1e-4, "roll": 4e-6, "roll_rate": 9e-8, "rate_of_turn": 1e-8}
    imu = deserialize_message(navigation.imu_bytes(5, "g/base_link_frd", math.pi / 2, 0.0, 0.01, 0.02, var), Imu)
    assert (imu.orientation.z, imu.orientation.w) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)))  # 090: a quarter turn about z down
    assert list(imu.orientation_covariance)[::4] == [4e-6, 4e-6, 1e-4] and imu.linear_acceleration_covariance[0] == -1.0
    assert (imu.angular_velocity.x, imu.angular_velocity.z) == (0.01, 0.02)
    # east at 5 m/s: the speed's error along east, the course's across it (north), scaled by the speed
    tw = deserialize_message(navigation.velocity_over_ground_bytes(5, "f", math.pi / 2, 5.0, 1e-4, 0.01), TwistWithCovarianceStamped)
    cov = list(tw.twist.covariance)
    assert (tw.twist.twist.linear.x, tw.twist.twist.linear.y) == pytest.approx((0.0, 5.0), abs=1e-12)
    assert (cov[0], cov[7]) == pytest.approx((25 * 1e-4, 0.01)) and cov[1] == cov[6] == pytest.approx(0.0, abs=1e-15)
    assert cov[14] == cov[21] == cov[28] == cov[35] == -1.0
