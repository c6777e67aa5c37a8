"""The environment the ROS 2 pip wheels need, as the project sets it (``ship_msgs.rosenv.configure``)."""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET

from ship_msgs import rosenv


def test_configure_fills_in_what_the_wheels_need_and_closes_discovery_to_this_host(tmp_path):
    env = rosenv.configure({"SHIP_BRIDGE_STATE_DIR": str(tmp_path / "state")})
    assert sys.prefix in env["AMENT_PREFIX_PATH"].split(":")
    assert (tmp_path / "state" / "log").is_dir() and env["ROS_LOG_DIR"] == str(tmp_path / "state" / "log")
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(rosenv.DDS_PROFILE)


def test_what_the_user_set_is_kept_their_own_dds_profile_included(tmp_path):
    for var in rosenv.PROFILE_VARIABLES:
        user = {"SHIP_BRIDGE_STATE_DIR": str(tmp_path), "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", var: "/etc/mine.xml"}
        env = rosenv.configure(dict(user))
        assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET" and env[var] == "/etc/mine.xml"
        assert all(env.get(v) in (None, "/etc/mine.xml") for v in rosenv.PROFILE_VARIABLES), env


def test_the_projects_dds_profile_sets_the_writers_heartbeat_period_and_nothing_else():
    ns = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    root = ET.parse(rosenv.DDS_PROFILE).getroot()
    writers = root.findall("p:data_writer", ns)
    assert len(root) == 1 and len(writers) == 1 and writers[0].get("is_default_profile") == "true"
    (times,) = writers[0]
    (period,) = times
    assert period.tag.endswith("heartbeatPeriod")
    seconds = int(period.find("p:sec", ns).text) + int(period.find("p:nanosec", ns).text) * 1e-9
    assert seconds == 0.05  # Fast DDS's default is 3 s (the file says what that cost)
