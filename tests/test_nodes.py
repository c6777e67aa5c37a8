"""In-process node tests on a private rclpy Context: the nodes' plumbing, and plant + autopilot in lockstep.

The behaviour between messages is tested without DDS (``test_lockstep.py``, ``test_autopilot_events.py``);
here the nodes' part: messages in and out, stamps and the graph's identity, and that the lockstep graph is
the model (no delay, no rounding beyond the heading's wrap).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from sensor_msgs.msg import JointState

from ship_autopilot.closed_loop import simulate
from ship_autopilot.core import AutopilotCore
from ship_autopilot.node import AutopilotNode
from ship_autopilot.pd import PDGains, pd_rudder_command
from ship_msgs import convert as C
from ship_msgs import topics as T
from ship_sim.lockstep import PlantRun
from ship_sim.node import PlantNode
from ship_sim.scenario import SetpointEvent
from ship_sim.vessel import vessel_info
from ship_msgs.auth import LinkKey
from spin import spin_until

KEY = LinkKey.generate()  # the run key the nodes under test share with the test

pytestmark = pytest.mark.ros

GAINS = PDGains(kp=16.0, kd=700.0)
LIMIT = math.radians(35)
GRAPH = "gtest"
FRAME = T.graph_frame(GRAPH)


@pytest.fixture
def autopilot_rig(ros_context):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    ap = AutopilotNode(AutopilotCore(GAINS, LIMIT), "rudder", GRAPH, KEY, context=ros_context)
    probe = Node("probe", context=ros_context)
    got: list[bytes] = []
    courses: list[bytes] = []
    probe.create_subscription(JointState, T.RUDDER_COMMAND.name, got.append, T.RUDDER_COMMAND.qos.subscriber(), raw=True)
    probe.create_subscription(JointState, T.SET_COURSE.name, courses.append, T.SET_COURSE.qos.subscriber(), raw=True)
    pub_state = probe.create_publisher(JointState, T.STATE.name, T.STATE.qos.to_rclpy())
    pub_order = probe.create_publisher(JointState, T.COURSE_ORDER.name, T.COURSE_ORDER.qos.to_rclpy())
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(ap.node)
    ex.add_node(probe)
    spin_until(ex.spin_once, lambda: pub_state.get_subscription_count() and pub_order.get_subscription_count() and ap.pub_command.get_subscription_count(),
               10, "the rig's publishers and the autopilot's command to match")
    yield ap, ex, pub_state, pub_order, got, courses
    ex.shutdown()
    probe.destroy_node()
    ap.node.destroy_node()


def _state(ns, heading, rate, key=KEY, names=("yaw", "rudder")):
    position, velocity = [heading, 0.0][: len(names)], [rate, 0.0][: len(names)]
    if key is None:
        return C.joint_state_bytes(ns, FRAME, names, position, velocity)
    return C.signed_joint_state(key, T.STATE.name, ns, FRAME, names, position, velocity)


def _order(deg, ns=0, key=KEY):
    if key is None:
        return C.joint_state_bytes(ns, FRAME, ("course",), (math.radians(deg),))
    return C.signed_joint_state(key, T.COURSE_ORDER.name, ns, FRAME, ("course",), (math.radians(deg),))


def _course(data):
    ns, _, joints = C.parse_joint_state(data, ("course",), key=KEY, topic=T.SET_COURSE.name)
    return ns, math.degrees(joints["course"][0])


def _command(data):
    ns, frame, cmd = C.parse_command(data, ("rudder",), key=KEY, topic=T.RUDDER_COMMAND.name)
    return ns, frame, cmd["rudder"]


def test_autopilot_answers_each_state_with_eq4_its_stamp_and_the_graphs_frame(autopilot_rig):
    ap, ex, pub_state, pub_order, got, courses = autopilot_rig
    pub_order.publish(_order(30.0, ns=700_000_000))
    spin_until(ex.spin_once, lambda: courses, 10, "the acknowledged course")
    assert _course(courses[-1]) == (700_000_000, pytest.approx(30.0))  # acknowledged with the order's stamp
    pub_state.publish(_state(1_200_000_000, math.radians(10), 0.001))
    spin_until(ex.spin_once, lambda: len(got) == 1, 10, "the answer to the state")
    ns, frame, cmd = _command(got[0])  # signed with the run's key
    assert ns == 1_200_000_000 and frame == FRAME
    assert cmd == pytest.approx(float(pd_rudder_command(math.radians(10), math.radians(30), 0.001, GAINS.kp, GAINS.kd, LIMIT)))


@pytest.mark.parametrize("forged", [None, LinkKey.generate()], ids=["unsigned", "another key"])
def test_a_state_or_an_order_without_the_run_key_is_not_taken(autopilot_rig, forged):
    """A copy of the graph's frame_id and stamp is not the graph's: not answered, not steered, alarmed."""
    ap, ex, pub_state, pub_order, got, courses = autopilot_rig
    pub_order.publish(_order(20.0))
    spin_until(ex.spin_once, lambda: len(courses) == 1, 10, "the acknowledged course")
    pub_order.publish(_order(90.0, ns=1, key=forged))
    pub_state.publish(_state(0, 1.0, 0.0, key=forged))
    pub_state.publish(_state(100_000_000, 1.0, 0.0))  # the graph's own, after both on the same writers: answered
    spin_until(ex.spin_once, lambda: got, 10, "the answer to the graph's state")  # an answer to the forged state would have come first
    assert [_command(m)[0] for m in got] == [100_000_000] and ap.foreign == 2 and ap.core.panel.is_active("foreign_input")
    assert [_course(c)[1] for c in courses] == [pytest.approx(20.0)]  # the forged order was never taken
    assert _command(got[0])[2] == pytest.approx(max(GAINS.kp * (math.radians(20) - 1.0), -LIMIT))


def test_a_state_that_fails_validation_is_answered_with_the_held_command(autopilot_rig):
    """Lockstep waits for an answer, so a bad gyro state of this graph is answered: the last good command, same stamp."""
    ap, ex, pub_state, pub_order, got, courses = autopilot_rig
    pub_order.publish(_order(20.0))
    spin_until(ex.spin_once, lambda: courses, 10, "the acknowledged course")
    pub_state.publish(_state(100_000_000, 0.0, 0.0))
    spin_until(ex.spin_once, lambda: len(got) == 1, 10, "the answer to the state")
    pub_state.publish(_state(200_000_000, float("nan"), 0.0))
    pub_state.publish(_state(300_000_000, 0.0, 0.0, names=("rudder",)))
    spin_until(ex.spin_once, lambda: len(got) == 3, 10, "the answers to the bad states")
    assert ap.rejected == 2
    assert [_command(m)[0] for m in got[1:]] == [200_000_000, 300_000_000]
    assert [_command(m)[2] for m in got[1:]] == [_command(got[0])[2]] * 2


def test_plant_and_autopilot_in_lockstep_reproduce_the_pure_closed_loop(ros_context, ore_carrier):
    """The node graph adds no delay and no rounding beyond the heading's wrap: it is the model; its position is the
    model's heading through the trapezoidal kinematics, with the current, on the state and the odometry alike."""
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from ship_sim.plant import PlantModel, initial, observe
    from ship_sim.position import Current, position_rate, step_position

    duration = 60.0
    run = PlantRun(lockstep=True, duration=duration, controllers=(T.AUTOPILOT,), settle=0.1,
                   setpoints=(SetpointEvent(time=0.0, course=math.radians(30)), SetpointEvent(time=30.0, course=math.radians(350))))
    current = Current(speed=0.6, direction=math.radians(120.0))
    plant = PlantNode(ore_carrier, run, vessel_info("ore_carrier"), GRAPH, KEY, readers=(), context=ros_context, start=(100.0, -50.0),
                      current=current)
    ap = AutopilotNode(AutopilotCore(GAINS, LIMIT), "rudder", GRAPH, KEY, wait_for=(T.PLANT,), context=ros_context)
    probe = Node("probe", context=ros_context)
    states: list[JointState] = []
    odometry: list[Odometry] = []
    probe.create_subscription(JointState, T.STATE.name, states.append, T.STATE.qos.recorder())
    probe.create_subscription(Odometry, T.ODOMETRY.name, odometry.append, T.ODOMETRY.qos.recorder())
    ex = SingleThreadedExecutor(context=ros_context)
    for n in (plant.node, ap.node, probe):
        ex.add_node(n)
    spin_until(ex.spin_once, lambda: plant.done and len(states) == 601 and len(odometry) == 601, 60, "the 60 s run's 601 states and odometry")
    assert plant.protocol.stats.timeouts == {T.AUTOPILOT: 0}
    ref = simulate(ore_carrier, GAINS.kp, GAINS.kd, [(0.0, math.radians(30)), (30.0, math.radians(350))], duration)
    heading = np.unwrap([m.position[0] for m in states])
    t = np.array([C.stamp_ns(m.header.stamp) for m in states]) * 1e-9
    np.testing.assert_allclose(t, ref.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(heading, ref.heading, rtol=0, atol=1e-9)
    np.testing.assert_allclose([m.position[1] for m in states], ref.rudder, rtol=0, atol=1e-9)
    assert {m.header.frame_id for m in states} == {FRAME}
    ne = [np.array([100.0, -50.0])]
    for k in range(len(ref.t) - 1):
        ne.append(step_position(ne[-1], (ref.heading[k], 0.0), (ref.heading[k + 1], 0.0), 7.0, 0.1, current))
    assert list(states[0].name[-2:]) == ["north", "east"]
    model = PlantModel(ore_carrier, 7.0, current)
    first = observe(model, initial(model, 0.0, (100.0, -50.0)))  # the node publishes the plant's observation, to the bit
    assert (list(states[0].position), list(states[0].velocity)) == (first.position + [100.0, -50.0], first.velocity + [first.north_dot, first.east_dot])
    np.testing.assert_allclose([m.position[-2:] for m in states], ne, rtol=0, atol=1e-6)
    np.testing.assert_allclose([m.velocity[-2:] for m in states], np.array(position_rate(ref.heading, 7.0, 0.0, current)).T, rtol=0, atol=1e-9)
    np.testing.assert_allclose([(m.pose.pose.position.x, m.pose.pose.position.y) for m in odometry], ne, rtol=0, atol=1e-6)
    assert {(m.header.frame_id, m.child_frame_id) for m in odometry} == {(T.world_frame(GRAPH), FRAME)}
    ex.shutdown()
    for n in (plant.node, ap.node, probe):
        n.destroy_node()
