"""An outside process on the graph's ROS domain, doing what a careless or hostile user on the host would.

Run as ``python tests/hostile_peer.py MODE [args]``; plain rclpy, no project code (an outsider has
none), default QoS as ``ros2 topic pub`` uses (reliable, volatile, depth 10) for the one-shot order;
every other attack's writer keeps its whole history and waits for every reader's acknowledgement
before it leaves: on a loaded host the graph takes them late, and none is lost to a writer's
short queue, so the test can check that every message is in the log and every refusal was
counted. Prints one JSON line with what it sent. Modes:

order COURSE          what ``ros2 topic pub --once /bridge/course_setpoint ...`` does with its default
                      wait and ``--keep-alive 1``: wait for one matching subscriber, publish once,
                      linger 1 s, leave
fuzz N RATE           N setpoints at RATE per second: NaN, inf, absurd and valid courses, the last valid 10.0
commands N RATE       N malformed commands (NaN, absurd, unknown or duplicate actuators, bad lengths,
                      oversized, another graph's frame), spread over both command topics
clock                 a transient-local /clock of sec -1, then 100 bad clocks
bias SECONDS          {name: [rudder], position: [0.6]} on /stabilizer/command at 10 Hz, current stamps,
                      half with the graph's own frame_id copied from /ship/state
states                states of another graph, and one with this graph's frame_id and a stamp 500 s ahead
copy SECONDS [READERS]  on every state of the graph, its frame_id and stamp copied onto 35 deg of rudder, a pod
                      command and a state 60 deg off (what steered the ship while identity was by value); first
                      the state's READERS (comma-separated node names; default autopilot,recorder) must read it
flood N VALUE         N copies of one setpoint as fast as they go (a history of N: the burst is kept whole)
route FRAME N,E ...   what ``ros2 topic pub --once -w 2 --keep-alive 1 /bridge/route nav_msgs/msg/Path "{header:
                      {frame_id: FRAME}, poses: [{pose: {position: {x: N, y: E}}}, ...]}"`` does: wait for both
                      readers (the autopilot and the recorder; no node relays a route), publish once, linger 1 s
"""

from __future__ import annotations

import functools
import json
import math
import random
import sys
import time

import rclpy
from rosgraph_msgs.msg import Clock
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from spin import spin_until  # tests/, this script's directory: test code, not the project's

DEFAULT = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
#: The other attacks' writers keep what they send until every reader has it (a loaded host takes it late).
KEPT = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def spinner(node):
    """``spin_once`` of ``node`` for :func:`spin.spin_until`."""
    return functools.partial(rclpy.spin_once, node)


def wait_matched(node, pub, n: int = 1, timeout: float = 30.0) -> None:
    """Until ``pub`` has ``n`` readers, as ``ros2 topic pub`` waits (only the one-shot order does this)."""
    spin_until(spinner(node), lambda: pub.get_subscription_count() >= n, timeout, f"{n} reader(s) of {pub.topic_name}")


def wait_readers(node, pub, names: tuple[str, ...], timeout: float = 60.0) -> None:
    """Until the nodes ``names`` read ``pub``'s topic and every reader of the topic has matched ``pub``.

    A count alone can be met by the wrong readers (a subscription of this peer's own, just
    destroyed, still counted): then a volatile burst misses a reader that matched late.
    """
    def matched() -> bool:
        readers = node.get_subscriptions_info_by_topic(pub.topic_name)
        return set(names) <= {r.node_name for r in readers} and pub.get_subscription_count() >= len(readers)

    spin_until(spinner(node), matched, timeout, f"{names} all matched on {pub.topic_name}")


def latest_state(node, timeout: float = 10.0) -> JointState:
    got: list[JointState] = []
    node.create_subscription(JointState, "/ship/state", got.append, DEFAULT)  # kept: see wait_readers
    spin_until(spinner(node), lambda: got, timeout, "a /ship/state on the domain")
    return got[-1]


def paced(items, rate: float):
    t = time.monotonic()
    for item in items:
        yield item
        t += 1.0 / rate
        time.sleep(max(0.0, t - time.monotonic()))


def delivered(pub, timeout: float = 30.0) -> None:
    """Wait until every reader has acknowledged everything sent (the writer keeps its whole history, so on a loaded
    host the burst arrives late, not lost): what a reader acknowledged is in its history, whenever it takes it.
    After ``timeout`` the peer says so on stderr and leaves: the test's exact counts then say what was lost."""
    from rclpy.duration import Duration

    if not pub.wait_for_all_acked(Duration(seconds=timeout)):
        print(f"{pub.topic_name}: not every reader acknowledged the burst within {timeout:g} s", file=sys.stderr, flush=True)


def order(node, course: float) -> dict:
    pub = node.create_publisher(Float64, "/bridge/course_setpoint", DEFAULT)
    wait_matched(node, pub, 1)
    pub.publish(Float64(data=course))
    # ros2 topic pub --once --keep-alive 1 (the default 0.1 s lost the order to every reader once on a host loaded by
    # two busy loops: the writer had matched, the readers' side had not yet; the README says so)
    time.sleep(1.0)
    return {"setpoints": 1}


def fuzz(node, n: int, rate: float) -> dict:
    pub = node.create_publisher(Float64, "/bridge/course_setpoint", QoSProfile(depth=n, reliability=ReliabilityPolicy.RELIABLE))
    wait_readers(node, pub, ("plant",))  # the console: the one reader of the orders
    rng = random.Random(1)
    bad = [math.nan, math.inf, -math.inf, 1e308, -5e6, 2e6]
    values = [rng.choice(bad) if rng.random() < 0.7 else rng.uniform(5.0, 15.0) + 360.0 * rng.randint(-2, 2) for _ in range(n - 1)] + [10.0]
    invalid = sum(1 for v in values if not math.isfinite(v) or abs(v) > 1e6)
    print("START", flush=True)
    for v in paced(values, rate):
        pub.publish(Float64(data=v))
    delivered(pub)
    return {"setpoints": n, "invalid": invalid}


def commands(node, n: int, rate: float, frame: str) -> dict:
    topics = ("/autopilot/rudder_command", "/stabilizer/command")
    pubs = {t: node.create_publisher(JointState, t, QoSProfile(depth=n, reliability=ReliabilityPolicy.RELIABLE)) for t in topics}
    for p in pubs.values():
        wait_readers(node, p, ("plant", "recorder"))

    def js(names, position, frame_id=""):
        m = JointState(name=names, position=position)
        m.header.frame_id = frame_id
        return m

    kinds = [
        lambda: js(["rudder"], [math.nan], frame),
        lambda: js(["rudder"], [1e9], frame),
        lambda: js(["thruster"], [0.1], frame),
        lambda: js(["rudder", "rudder"], [0.1, 0.2], frame),
        lambda: js(["rudder"], [0.1, 0.2], frame),
        lambda: js([f"j{i}" for i in range(100)], [0.0] * 100, frame),  # oversized: beyond the contract's 16 joints
        lambda: js(["rudder"], [0.1], "gother/base_link_frd"),  # another graph's
        lambda: js(["rudder"], [0.1]),  # no identity at all
        lambda: js([], [], frame),  # names no actuator
    ]
    per_topic = {t: 0 for t in topics}
    print("START", flush=True)
    for k in paced(range(n), rate):
        topic = topics[k % 2]
        pubs[topic].publish(kinds[k % len(kinds)]())
        per_topic[topic] += 1
    for p in pubs.values():
        delivered(p)
    return {"commands": per_topic}


def clock(node) -> dict:
    latched = node.create_publisher(Clock, "/clock", QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                                               durability=DurabilityPolicy.TRANSIENT_LOCAL))
    # no node of the graph reads /clock (the recorder writes the plant's from its states): nobody to wait for; the graph's
    # nodes must simply not mind it, whoever listens
    msg = Clock()
    msg.clock.sec = -1
    latched.publish(msg)
    pub = node.create_publisher(Clock, "/clock", KEPT)
    rng = random.Random(2)
    for _ in range(100):
        msg = Clock()
        msg.clock.sec = rng.choice([-5, -2_000_000_000, 2_000_000_000, 0, 7])
        msg.clock.nanosec = rng.choice([0, 999_999_999])
        pub.publish(msg)
        time.sleep(0.002)
    delivered(pub)  # the latched message went to its matched reader before the burst, on the same reader queue
    return {"clocks": 101}


def bias(node, seconds: float) -> dict:
    frame = latest_state(node).header.frame_id
    pub = node.create_publisher(JointState, "/stabilizer/command", KEPT)
    wait_readers(node, pub, ("plant", "recorder"))
    states: list[JointState] = []
    node.create_subscription(JointState, "/ship/state", states.append, DEFAULT)
    sent = 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
        if states:
            m = JointState(name=["rudder"], position=[0.6])
            m.header.stamp = states[-1].header.stamp
            m.header.frame_id = frame if sent % 2 else ""
            pub.publish(m)
            sent += 1
    delivered(pub)
    return {"commands": sent}


def alarm_naming(node, status: str, text: str):
    """A reader of ``/diagnostics``; it returns the first message of ``status`` whose text holds ``text``, or None."""
    from diagnostic_msgs.msg import DiagnosticArray

    seen: list[str] = []
    node.create_subscription(DiagnosticArray, "/diagnostics",
                             lambda m: seen.extend(s.message for s in m.status if s.name == status and text in s.message), DEFAULT)
    return lambda: seen[0] if seen else None


def states(node) -> dict:
    own = latest_state(node)
    alarmed = alarm_naming(node, "autopilot/foreign_publisher", node.get_name())  # before it can be raised
    pub = node.create_publisher(JointState, "/ship/state", KEPT)
    wait_readers(node, pub, ("autopilot", "recorder"))  # and the test's watcher, and this peer's own reader
    for k in range(20):
        m = JointState(name=["yaw", "rudder"], position=[1.0, 0.0], velocity=[0.0, 0.0])
        m.header.frame_id = "gintruder/base_link_frd"
        m.header.stamp.sec = k
        pub.publish(m)
        time.sleep(0.01)
    forged = JointState(name=["yaw", "rudder"], position=[2.0, 0.0], velocity=[0.0, 0.0])
    forged.header.frame_id = own.header.frame_id
    forged.header.stamp.sec = own.header.stamp.sec + 500
    pub.publish(forged)
    delivered(pub)
    # the graph's introspection looks once a second: this publisher stays until the autopilot has named it
    text = spin_until(spinner(node), alarmed, 60, "the autopilot's foreign_publisher alarm naming this peer")
    return {"foreign_states": 20, "forged_states": 1, "alarm": text}


def flood(node, n: int, value: float) -> dict:
    # a burst kept whole on the sender's side (its history holds it until every reader has it)
    pub = node.create_publisher(Float64, "/bridge/course_setpoint", QoSProfile(depth=n, reliability=ReliabilityPolicy.RELIABLE))
    wait_readers(node, pub, ("plant",))
    t0 = time.monotonic()
    for _ in range(n):
        pub.publish(Float64(data=value))
    wall = time.monotonic() - t0
    delivered(pub)
    return {"setpoints": n, "wall_s": wall}


def route(node, frame: str, waypoints: list[str]) -> dict:
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path

    msg = Path()
    msg.header.frame_id = frame
    for text in waypoints:
        north, east = (float(v) for v in text.split(","))
        pose = PoseStamped()
        pose.pose.position.x, pose.pose.position.y = north, east
        msg.poses.append(pose)
    pub = node.create_publisher(Path, "/bridge/route", DEFAULT)
    wait_matched(node, pub, 2)
    pub.publish(msg)
    time.sleep(1.0)  # --keep-alive 1, as for the order
    return {"waypoints": len(waypoints)}


def copy(node, seconds: float, readers: tuple[str, ...] = ("autopilot", "recorder")) -> dict:
    """The attack that steered the ship when identity was by value: on every state, a command with its frame_id and its
    stamp copied, 35 deg of rudder, on both command topics; and a state with the latest frame_id and stamp, 60 deg off."""
    pubs = {t: node.create_publisher(JointState, t, KEPT) for t in ("/autopilot/rudder_command", "/stabilizer/command", "/ship/state")}
    for t in ("/autopilot/rudder_command", "/stabilizer/command"):
        wait_readers(node, pubs[t], ("plant", "recorder"))
    wait_readers(node, pubs["/ship/state"], readers)
    states: list[JointState] = []
    node.create_subscription(JointState, "/ship/state", states.append, DEFAULT)
    sent = {t: 0 for t in pubs}
    answered = None
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
        own = [m for m in states if len(m.effort) == 4]  # the plant's (signed), not this peer's own copies coming back
        if not own or own[-1].header.stamp == answered:
            continue
        last = own[-1]
        answered = last.header.stamp
        for t, names, position in (("/autopilot/rudder_command", ["rudder"], [math.radians(35)]),
                                   ("/stabilizer/command", ["fin", "pod"], [0.0, math.radians(20)])):
            m = JointState(name=names, position=position)
            m.header.stamp, m.header.frame_id = last.header.stamp, last.header.frame_id
            pubs[t].publish(m)
            sent[t] += 1
        forged = JointState(name=list(last.name), position=list(last.position), velocity=list(last.velocity))
        forged.header.stamp, forged.header.frame_id = last.header.stamp, last.header.frame_id
        forged.position[0] += math.radians(60)  # the heading 60 deg off
        forged.header.stamp.nanosec = (forged.header.stamp.nanosec + 1) % 1_000_000_000  # a stamp no one has used
        pubs["/ship/state"].publish(forged)
        sent["/ship/state"] += 1
    for pub in pubs.values():
        delivered(pub)
    return {"sent": sent}


def main() -> None:
    mode, args = sys.argv[1], sys.argv[2:]
    rclpy.init()
    node = rclpy.create_node(f"vandal_{mode}")
    try:
        if mode == "order":
            out = order(node, float(args[0]))
        elif mode == "fuzz":
            out = fuzz(node, int(args[0]), float(args[1]))
        elif mode == "commands":
            out = commands(node, int(args[0]), float(args[1]), latest_state(node).header.frame_id)
        elif mode == "clock":
            out = clock(node)
        elif mode == "bias":
            out = bias(node, float(args[0]))
        elif mode == "states":
            out = states(node)
        elif mode == "copy":
            out = copy(node, float(args[0]), *([tuple(args[1].split(","))] if len(args) > 1 else []))
        elif mode == "flood":
            out = flood(node, int(args[0]), float(args[1]))
        elif mode == "route":
            out = route(node, args[0], args[1:])
        else:
            raise SystemExit(f"unknown mode {mode}")
        print(json.dumps(out), flush=True)
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
