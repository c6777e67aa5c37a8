"""The real node graph, each node its own process: a scenario run, its log, and replay (live runs: test_hostile.py).

These start bringup as a user would. The ROS domain is private to this test session (see conftest),
so nothing here hears or disturbs another graph on the machine.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ship_bridge.bag import read_messages, read_raw
from ship_bridge.run import run_scenario
from ship_msgs import convert as C
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey
from spin import spin_until

pytestmark = pytest.mark.graph

DURATION = 240.0


@pytest.fixture(scope="module")
def scenario_run(tmp_path_factory):
    """One lockstep scenario run through bringup, shared by the tests that read its log."""
    import yaml

    tmp = tmp_path_factory.mktemp("graph")
    params = tmp / "autopilot_params.yaml"  # as ros2 param dump /autopilot writes it; the limit only changes when an alarm sounds
    params.write_text(yaml.safe_dump({"/autopilot": {"ros__parameters": {"off_heading_limit_deg": 25.0, "graph_id": "gdumped"}}}))
    scenario = {"vessel": "ore_carrier", "duration_s": DURATION, "seed": 3, "initial_heading_deg": 350.0, "name": "short_turn",
                "setpoints": [{"time_s": 0.0, "course_deg": 20.0}], "yaw_disturbance": {"std_deg_s": 0.02, "correlation_time_s": 10.0},
                "parameters": [str(params)]}
    result = run_scenario(scenario, log_dir=tmp / "logs", timeout=120).check()
    return result.summary, result.stdout


def test_scenario_summary(scenario_run):
    summary, stdout = scenario_run
    assert summary["plant"]["steps"] == int(DURATION / 0.1)
    assert summary["plant"]["controller_timeouts"] == {"autopilot": 0}
    change = summary["course_changes"][0]
    assert change["change_deg"] == pytest.approx(30.0)  # 350 -> 20 the short way, to starboard
    assert 0 < change["rise_time_s"] < 120 and change["overshoot_deg"] < 0.5
    assert "== ship-bridge run summary" in stdout and summary["log"] in stdout
    used = summary["nodes"]["autopilot"]["parameters"]
    assert used["off_heading_limit_deg"] == 25.0 and used["gains.kp"] > 0  # the scenario's parameters file, the rest the files'


def test_log_opens_with_rosbags_and_mcap_ros2_with_sensible_counts(scenario_run):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    log = Path(scenario_run[0]["log"])
    n = int(DURATION / 0.1) + 1
    with AnyReader([log], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        conn = [c for c in reader.connections if c.topic == T.STATE.name]
        last = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=conn)][-1]
    assert counts[T.CLOCK.name] == counts[T.STATE.name] == counts[T.RUDDER_COMMAND.name] == n
    assert counts[T.HEADING_DEG.name] == counts[T.RUDDER_DEG.name] == int(DURATION) + 1  # the human edge at 1 Hz
    assert counts[T.COURSE_ORDER.name] == 1 and counts[T.SET_COURSE.name] == 1
    assert list(last.name) == ["yaw", "rudder", "north", "east"]
    assert abs(math.degrees(last.position[0]) - 20.0) < 3.0
    decoded = list(read_messages(log, [T.RUDDER_COMMAND.name]))
    assert len(decoded) == n and decoded[-1][1] == int(DURATION * 1e9)


def test_replayed_sensor_messages_give_the_recorded_commands_exactly(scenario_run, ros_context):
    """Feed the log's setpoint and gyro states to a fresh autopilot: every command matches bit for bit.

    Tolerance zero: in lockstep the autopilot saw exactly these messages and computes with the
    same floating-point operations, so any difference is a real change of behaviour.
    """
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from ship_autopilot.node import AutopilotNode

    from ship_autopilot.setup import load_autopilot
    from ship_sim.scenario import load_run

    log = Path(scenario_run[0]["log"])
    key = LinkKey.generate()  # the log keeps no tags: the test signs with a key of its own, which the autopilot holds
    core, _ = load_autopilot("default", "default", math.radians(35), 0.1)
    ap = AutopilotNode(core, "rudder", load_run(log / "run.yaml").graph_id, key, context=ros_context)
    probe = Node("replay", context=ros_context)
    commands: list[JointState] = []
    courses: list[JointState] = []
    probe.create_subscription(JointState, T.RUDDER_COMMAND.name, commands.append, T.RUDDER_COMMAND.qos.subscriber())
    probe.create_subscription(JointState, T.SET_COURSE.name, courses.append, T.SET_COURSE.qos.subscriber())
    pubs = {t.name: probe.create_publisher(t.msg_class, t.name, t.qos.to_rclpy()) for t in (T.STATE, T.COURSE_ORDER)}
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(ap.node)
    ex.add_node(probe)

    spin_until(ex.spin_once, lambda: all(p.get_subscription_count() for p in pubs.values()), 5, "the autopilot's subscriptions")
    # Within one instant an order applies before the state (the plant waits for its acknowledgement).
    msgs = sorted(read_raw(log, [T.STATE.name, T.COURSE_ORDER.name]), key=lambda m: (m.log_time, m.topic != T.COURSE_ORDER.name))
    for m in msgs:
        replies = courses if m.topic == T.COURSE_ORDER.name else commands
        n = len(replies)
        pubs[m.topic].publish(C.signed_again(key, m.topic, m.data))
        spin_until(ex.spin_once, lambda: len(replies) > n, 5, f"the answer to {m.topic} at {m.log_time} ns")
    recorded = [m.position[0] for _, _, m in read_messages(log, [T.RUDDER_COMMAND.name])]
    replayed = [m.position[0] for m in commands]
    assert len(replayed) == len(recorded) == int(DURATION / 0.1) + 1
    assert np.array_equal(replayed, recorded)
    ex.shutdown()
    ap.node.destroy_node()
    probe.destroy_node()
