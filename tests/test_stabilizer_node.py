"""The stabilizer node and the pod sharing: in-process node tests, and the whole bridge graph replayed.

The bridge run (cruise ship, sea state 5, autopilot + stabilizer, a course change) is started once through
bringup; its log must be readable, hold every cruise-ship topic, and replay into a fresh stabilizer and a fresh
autopilot to the recorded commands, bit for bit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from roll_stabilizer.config import load_stabilizer_config
from roll_stabilizer.controller import step
from roll_stabilizer.core import StabilizerCore
from roll_stabilizer.node import StabilizerNode
from roll_stabilizer.sharing import PodShareModel, stabilizer_state
from roll_stabilizer.stabilizer import design_stabilizer, plant_family
from ship_bridge.bag import read_messages, read_raw
from ship_bridge.replay import Handshake, ReplayOptions, Replayer
from ship_bridge.run import run_scenario
from ship_msgs import convert as C
from ship_msgs import topics as T
from ship_sim.cruise import pods
from ship_sim.vessel import VesselContext, load_vessel
from ship_msgs.auth import LinkKey
from spin import spin_until

KEY = LinkKey.generate()  # the run key the nodes under test share with the test

NAMES = ("sway", "roll", "yaw", "fin", "pod")


@pytest.fixture(scope="module")
def cruise():
    vessel = load_vessel("cruise_ship", VesselContext(speed_kn=23.0))
    design = design_stabilizer(load_stabilizer_config("bridge"), plant_family(vessel), vessel.sample_period)
    p = vessel.model.params.pods
    return vessel, design.controller, PodShareModel(p.natural_frequency, p.damping_ratio, vessel.sample_period)


def test_pod_share_model_is_the_pods_second_order_response(cruise):
    vessel, _, model = cruise
    p = vessel.model.params.pods
    share, out = np.zeros(2), []
    for _ in range(60):
        share = model.step(share, math.radians(5.0))
        out.append(share[0])
    t = np.arange(1, 61) * vessel.sample_period
    np.testing.assert_allclose(out, pods.step_response(t, 0.0, math.radians(5.0), p), rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="expected positive omega, zeta and period"):
        PodShareModel(3.0, 0.0, 0.1)


def test_stabilizer_state_leaves_the_heading_to_the_autopilot():
    joints = {"sway": (1.0, 0.2), "roll": (0.05, 0.01), "yaw": (math.radians(350), 0.003), "fin": (0.1, 0.0), "pod": (0.3, 0.1)}
    share = np.array([0.02, 0.004])
    x = stabilizer_state(joints, None, share)
    np.testing.assert_array_equal(x, [0.2, 0.01, 0.003, 0.05, 0.0, 0.1, 0.004, 0.02])  # own pod share, not the measured 0.3
    held = stabilizer_state(joints, math.radians(10), share)
    assert held[4] == pytest.approx(math.radians(-20))  # the short way round


def _state(ns, roll=0.05, rate=0.02):
    return C.read_joint_state(C.joint_state(ns, NAMES, [0.0, roll, 0.1, 0.0, 0.0], [0.1, rate, 0.001, 0.0, 0.0]))[1]


def test_core_is_off_before_switch_on_then_commands_eq43(cruise):
    vessel, controller, model = cruise
    core = StabilizerCore(controller, model, switch_on_time=0.1, hold_heading=True)
    assert list(core.state(0, _state(0))) == [0.0, 0.0]
    u1 = core.state(100_000_000, _state(100_000_000))
    xi = controller.initial_state()
    _, xi = step(controller, xi, stabilizer_state(_state(0), None, np.zeros(2)), 0.1, active=False)
    u, _ = step(controller, xi, stabilizer_state(_state(100_000_000), 0.1, np.zeros(2)), 0.1, active=True)
    assert list(u1) == pytest.approx(list(u), abs=1e-15) and abs(u1[0]) > 0


def test_invalid_state_and_missing_gain_command_zero_with_alarms(cruise):
    vessel, controller, model = cruise
    core = StabilizerCore(controller, model, switch_on_time=0.0)
    assert list(core.invalid_state(0, "NaN roll")) == [0.0, 0.0] and core.panel.is_active("rejected_input")
    assert list(core.state(50, _state(50))) != [0.0, 0.0] and not core.panel.is_active("rejected_input")
    assert core.state(10, _state(10)) is None and core.rejected == 2  # older than the last state: refused, not answered
    ungained = StabilizerCore(None, model, switch_on_time=0.0)
    assert list(ungained.state(0, _state(0))) == [0.0, 0.0] and ungained.panel.is_active("no_valid_gains")


@pytest.mark.ros
def test_node_answers_its_graphs_states_with_the_cores_command(ros_context, cruise):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    vessel, controller, model = cruise
    node = StabilizerNode(StabilizerCore(controller, model, 0.0), "gtest", KEY, context=ros_context)
    reference = StabilizerCore(controller, model, 0.0)
    probe = Node("probe", context=ros_context)
    got: list = []
    probe.create_subscription(JointState, T.STABILIZER_COMMAND.name, got.append, T.STABILIZER_COMMAND.qos.subscriber())
    pub = probe.create_publisher(JointState, T.STATE.name, T.STATE.qos.to_rclpy())
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node.node)
    ex.add_node(probe)
    try:
        spin_until(ex.spin_once, lambda: pub.get_subscription_count() and node.pub_command.get_subscription_count(), 10,
                   "the stabilizer's state and command topics to match")
        for ns, key in ((0, None), (0, KEY), (100_000_000, KEY)):  # a copy without the run's tag, then the graph's own
            args = (ns, "gtest/base_link_frd", NAMES, [0.0, 0.05, 0.1, 0.0, 0.0], [0.1, 0.02, 0.001, 0.0, 0.0])
            pub.publish(C.joint_state_bytes(*args) if key is None else C.signed_joint_state(key, T.STATE.name, *args))
        spin_until(ex.spin_once, lambda: len(got) >= 2, 5, "the answers to the graph's two states")
        assert [C.stamp_ns(m.header.stamp) for m in got] == [0, 100_000_000] and node.foreign == 1
        expected = [list(reference.state(ns, _state(ns))) for ns in (0, 100_000_000)]
        assert [list(m.position) for m in got] == expected and list(got[0].name) == ["fin", "pod"]
    finally:
        ex.shutdown()
        probe.destroy_node()
        node.node.destroy_node()


@pytest.fixture(scope="module")
def bridge_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bridge")
    scenario = {"vessel": "cruise_ship", "speed_kn": 23.0, "duration_s": 120.0, "seed": 1, "name": "bridge_short",
                "setpoints": [{"time_s": 0.0, "course_deg": 0.0}, {"time_s": 20.0, "course_deg": 30.0}],
                "waves": {"kind": "irregular", "significant_height_m": 3.25, "modal_period_s": 16.0, "direction_deg": 90.0}}
    return run_scenario(scenario, log_dir=tmp / "logs", timeout=300).check().summary


@pytest.mark.graph
def test_bridge_log_holds_every_cruise_topic(bridge_run):
    from rosbags.highlevel import AnyReader

    log = Path(bridge_run["log"])
    assert bridge_run["plant"]["controller_timeouts"] == {"autopilot": 0, "stabilizer": 0}
    n = 1201
    with AnyReader([log]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    for topic in (T.CLOCK, T.STATE, T.RUDDER_COMMAND, T.STABILIZER_COMMAND, T.WAVE_ELEVATION):
        assert counts[topic.name] == n, topic.name
    assert counts[T.ROLL_DEG.name] == 121
    fin = np.array([m.position[0] for _, _, m in read_messages(log, [T.STABILIZER_COMMAND.name])])
    pod = np.array([m.position[1] for _, _, m in read_messages(log, [T.STABILIZER_COMMAND.name])])
    assert 0 < np.max(np.abs(fin)) <= math.radians(20) + 1e-12 and 0 < np.max(np.abs(pod)) <= math.radians(5) + 1e-12
    waves = [m.data for _, _, m in read_messages(log, [T.WAVE_ELEVATION.name])]
    assert 0.3 < np.std(waves) < 2.0  # Hs 3.25 m: std Hs/4 = 0.81 m


@pytest.mark.graph
def test_replay_into_fresh_stabilizer_and_autopilot_gives_the_recorded_commands(bridge_run, ros_context, cruise):
    """Tolerance zero, as for the autopilot alone: same inputs, same arithmetic, same bytes."""
    from rclpy.executors import SingleThreadedExecutor

    from ship_autopilot.node import AutopilotNode

    from ship_autopilot.setup import load_autopilot
    from ship_sim.scenario import load_run

    vessel, controller, model = cruise
    log = Path(bridge_run["log"])
    graph = load_run(log / "run.yaml").graph_id
    stab = StabilizerNode(StabilizerCore(controller, model, 0.0, hold_heading=False), graph, KEY, context=ros_context)
    core, _ = load_autopilot("cruise_pod", "cruise", vessel.steering_limit, vessel.sample_period)
    ap = AutopilotNode(core, vessel.steering_joint, graph, KEY, context=ros_context)
    options = ReplayOptions(topics=(T.STATE.name, T.COURSE_ORDER.name), rate=math.inf, key=KEY,
                            handshakes=(Handshake(T.STATE.name, T.STABILIZER_COMMAND.name), Handshake(T.STATE.name, T.RUDDER_COMMAND.name),
                                        Handshake(T.COURSE_ORDER.name, T.SET_COURSE.name)))
    replayer = Replayer(log, options, context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(stab.node)
    ex.add_node(ap.node)
    try:
        result = replayer.run(ex)  # each state's answers awaited by their stamps (a late one is a timeout)
    finally:
        ex.shutdown()
        replayer.destroy()
        stab.node.destroy_node()
        ap.node.destroy_node()
    for topic in (T.STABILIZER_COMMAND.name, T.RUDDER_COMMAND.name):
        recorded = [m.data for m in read_raw(log, [topic])]
        assert [m.data for m in result.answers[topic]] == recorded, topic
    assert result.timeouts == {T.STABILIZER_COMMAND.name: 0, T.RUDDER_COMMAND.name: 0, T.SET_COURSE.name: 0}
