"""Replay: a lockstep log fed back into a fresh autopilot gives the recorded commands byte for byte;
timed replay delivers the recorded bytes; bad logs are refused with errors that name the cause."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest
import yaml

from ship_bridge.bag import LogError, mcap_file, read_raw
from ship_bridge.replay import Handshake, ReplayOptions, Replayer, open_for_replay
from ship_bridge.run import run_scenario
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey
from scenario_files import write_scenario
from spin import spin_until

DURATION = 30.0


@pytest.fixture(scope="module")
def lockstep_log(tmp_path_factory) -> Path:
    """A 30 s lockstep run with two course changes and a seeded yaw disturbance."""
    tmp = tmp_path_factory.mktemp("replay")
    scenario = write_scenario(tmp, {
        "vessel": "ore_carrier", "duration_s": DURATION, "seed": 11, "initial_heading_deg": 10.0,
        "setpoints": [{"time_s": 0.0, "course_deg": 25.0}, {"time_s": 15.0, "course_deg": 5.0}],
        "yaw_disturbance": {"std_deg_s": 0.05, "correlation_time_s": 10.0}}, "replay_short")
    s = run_scenario(scenario, log_dir=tmp / "logs", timeout=120).check().summary
    assert s["plant"]["controller_timeouts"] == {"autopilot": 0}
    return Path(s["log"])


def _spin_setup(ros_context, *nodes):
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor(context=ros_context)
    for n in nodes:
        ex.add_node(n)
    return ex


def test_fresh_autopilot_reproduces_the_recorded_commands_byte_for_byte(lockstep_log, ros_context):
    """Tolerance zero: the autopilot sees the very bytes it saw in the run, so its answers must be the same bytes."""
    from ship_autopilot.node import AutopilotNode
    from ship_autopilot.setup import load_autopilot
    from ship_sim.scenario import load_run

    core, _ = load_autopilot("default", "default", math.radians(35), 0.1)
    key = LinkKey.generate()  # the log keeps no tags: the replay signs with a key of its own, which the autopilot holds
    ap = AutopilotNode(core, "rudder", load_run(lockstep_log / "run.yaml").graph_id, key, context=ros_context)
    options = ReplayOptions(
        topics=(T.STATE.name, T.COURSE_ORDER.name), rate=math.inf, key=key,
        handshakes=(Handshake(T.STATE.name, T.RUDDER_COMMAND.name), Handshake(T.COURSE_ORDER.name, T.SET_COURSE.name)),
    )
    replayer = Replayer(lockstep_log, options, context=ros_context)
    ex = _spin_setup(ros_context, ap.node)
    try:
        result = replayer.run(ex)
    finally:
        ex.shutdown()
        replayer.destroy()
        ap.node.destroy_node()
    recorded = [m.data for m in read_raw(lockstep_log, [T.RUDDER_COMMAND.name])]
    recorded_ack = [m.data for m in read_raw(lockstep_log, [T.SET_COURSE.name])]
    assert result.timeouts == {T.RUDDER_COMMAND.name: 0, T.SET_COURSE.name: 0}
    assert len(recorded) == int(DURATION / 0.1) + 1 and len(recorded_ack) == 2
    assert [m.data for m in result.answers[T.RUDDER_COMMAND.name]] == recorded
    assert [m.data for m in result.answers[T.SET_COURSE.name]] == recorded_ack


def test_timed_replay_delivers_the_recorded_bytes_with_the_logs_clock(lockstep_log, ros_context):
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64

    probe = Node("probe", context=ros_context)
    got: dict[str, list[bytes]] = {T.HEADING_DEG.name: [], T.CLOCK.name: []}
    for topic, cls in ((T.HEADING_DEG.name, Float64), (T.CLOCK.name, Clock)):
        probe.create_subscription(cls, topic, lambda data, t=topic: got[t].append(data), 1000, raw=True)
    replayer = Replayer(lockstep_log, ReplayOptions(topics=(T.HEADING_DEG.name,), rate=100.0, wait_subscribers=1), context=ros_context)
    recorded = {topic: [m.data for m in read_raw(lockstep_log, [topic])] for topic in got}
    ex = _spin_setup(ros_context, probe)
    try:
        result = replayer.run(ex)
        spin_until(ex.spin_once, lambda: all(len(got[t]) >= len(recorded[t]) for t in got), 10, "every replayed message at the probe")
    finally:
        ex.shutdown()
        replayer.destroy()
        probe.destroy_node()
    assert got == recorded
    assert result.published == (int(DURATION / 0.1) + 1) + (int(DURATION) + 1)  # /clock each step, heading at 1 Hz


# ---- bad input ---------------------------------------------------------------------------------

def test_missing_empty_and_junk_logs(tmp_path):
    with pytest.raises(LogError, match="no such log"):
        open_for_replay(tmp_path / "nope.mcap", ReplayOptions())
    (tmp_path / "empty.mcap").write_bytes(b"")
    with pytest.raises(LogError, match="empty file"):
        open_for_replay(tmp_path / "empty.mcap", ReplayOptions())
    (tmp_path / "junk.mcap").write_bytes(b"PK\x03\x04 a zip file, not a log" * 4)
    with pytest.raises(LogError, match="not a readable MCAP"):
        open_for_replay(tmp_path / "junk.mcap", ReplayOptions())


def test_truncated_log_is_refused_unless_allowed(lockstep_log, tmp_path):
    data = mcap_file(lockstep_log).read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) - 100])  # the footer and part of the summary are gone
    with pytest.raises(LogError, match=r"truncated MCAP \(no footer: was the recorder killed\?\); \d+ messages readable"):
        open_for_replay(cut, ReplayOptions())
    cut.write_bytes(data[:20])
    with pytest.raises(LogError, match="ends before its header"):
        open_for_replay(cut, ReplayOptions(allow_truncated=True))


def test_non_ros2_profile_is_refused(ros1_mcap):
    with pytest.raises(LogError, match="profile is 'ros1', expected 'ros2'"):
        open_for_replay(ros1_mcap, ReplayOptions())


def _edited_copy(log: Path, tmp_path: Path, edit) -> Path:
    copy = tmp_path / log.name
    shutil.copytree(log, copy)
    doc = yaml.safe_load((copy / "metadata.yaml").read_text())
    edit(doc["rosbag2_bagfile_information"])
    (copy / "metadata.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    return copy


def _topic(info, name):
    return next(e for e in info["topics_with_message_count"] if e["topic_metadata"]["name"] == name)


@pytest.mark.parametrize("edit, message", [
    (lambda i: _topic(i, T.STATE.name).update(message_count=7), r"topic /ship/state has message_count 7, the MCAP says 301"),
    (lambda i: i.update(message_count=1), r"message_count is 1, the MCAP says"),
    (lambda i: _topic(i, T.STATE.name)["topic_metadata"].update(name="/ship/other"), r"/ship/other is listed but the MCAP has no such channel.*\['/ship/state'\] have messages"),
    (lambda i: _topic(i, T.STATE.name)["topic_metadata"].update(type="sensor_msgs/msg/Imu"), r"has type sensor_msgs/msg/Imu, the MCAP says sensor_msgs/msg/JointState"),
    (lambda i: _topic(i, T.CLOCK.name)["topic_metadata"]["offered_qos_profiles"][0].update(durability="transient_local"),
     r"topic /clock has offered_qos_profiles \[\{.*'durability': 'transient_local'.*\}\], the MCAP says \[\{.*'durability': 'volatile'"),
    (lambda i: i.pop("topics_with_message_count"), "malformed rosbag2 metadata"),
])
def test_metadata_that_disagrees_with_its_mcap_is_refused(lockstep_log, tmp_path, edit, message):
    with pytest.raises(LogError, match=message):
        open_for_replay(_edited_copy(lockstep_log, tmp_path, edit), ReplayOptions())


def test_unknown_topic_and_uninstalled_type(tmp_path, lockstep_log):
    from mcap.writer import Writer

    with pytest.raises(LogError, match=r"no topic\(s\) \['/no/such'\] in the log"):
        open_for_replay(lockstep_log, ReplayOptions(topics=("/no/such",)))
    path = tmp_path / "alien.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="test")
        sid = w.register_schema(name="alien_msgs/msg/Probe", encoding="ros2msg", data=b"float64 x\n")
        cid = w.register_channel(topic="/alien", message_encoding="cdr", schema_id=sid)
        w.add_message(channel_id=cid, log_time=0, publish_time=0, data=b"\x00\x01\x00\x00" + b"\x00" * 8)
        w.finish()
    with pytest.raises(LogError, match=r"type alien_msgs/msg/Probe of topic /alien is not installed \(no Python package alien_msgs.msg\)"):
        open_for_replay(path, ReplayOptions())


def test_bad_options():
    with pytest.raises(ValueError, match="rate: expected a positive"):
        ReplayOptions(rate=0.0)
    with pytest.raises(ValueError, match="cannot loop"):
        ReplayOptions(loop=True, handshakes=(Handshake(T.STATE.name, T.RUDDER_COMMAND.name),))
