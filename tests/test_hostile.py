"""A hostile or careless host: every class of attack run by outside processes against one live graph.

One live ore-carrier graph (``--restart``, 10x real time) takes, in order: a user's one-shot order,
a fuzz of 10,000 setpoints and 20,000 malformed commands, bad ``/clock`` messages, a rudder bias
on the stabilizer's topic, copies of the graph's frame_id and stamps on every command topic and on
``/ship/state``, states of another graph and a forged one, a flood of 10,000 setpoints, a second
bringup on the same domain, the recorder killed, the autopilot killed. The outside
processes are plain rclpy (``tests/hostile_peer.py``). Each test below asserts one class from the
MCAP log, the summary and ``/diagnostics`` of that one run.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ship_bridge.bag import read_messages, read_raw, scan_log
from live_session import client_context
from ship_bridge.run import LiveGraph
from ship_msgs import convert as C
from ship_msgs import topics as T

pytestmark = pytest.mark.graph

PEER = [sys.executable, str(Path(__file__).with_name("hostile_peer.py"))]
RTF = 10.0
#: The full fuzz of issue 12, 10,000 setpoints at 1 kHz and 20,000 malformed commands at 2 kHz, with the real-time
#: factor it leaves, is a benchmark: ``scripts/bench_hostile.py`` runs this module with SHIP_BRIDGE_HOSTILE=full.
#: Beside other CPU-bound work a 2-core host cannot wake the nodes 3,000 times a second, and DDS drops what a
#: reader's queue cannot hold (measured with two busy loops: 8,083 of 20,301 commands arrived). ``make test`` runs
#: the same attack, every message counted, with a tenth of the messages at a fifth of the rates.
FULL = os.environ.get("SHIP_BRIDGE_HOSTILE") == "full"
FUZZ_SETPOINTS, FUZZ_COMMANDS = (10_000, 20_000) if FULL else (1_000, 2_000)
FUZZ_RATES = (1000.0, 2000.0) if FULL else (200.0, 400.0)  # setpoints, commands [1/s]
#: One burst of setpoints, as fast as it goes, from a writer that keeps its history. Full: as deep as the recorder's
#: queue (topics.INBOUND_DEPTH); make test: half of it.
FLOOD = 10_000 if FULL else 5_000


def peer(*args: str, timeout: float = 120.0) -> dict:
    proc = subprocess.run([*PEER, *map(str, args)], capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


class Watcher:
    """The test's own reader of the graph: states with the wall time they came, /autopilot/set_course.

    Raw subscriptions parsed with the contract's bounded CDR reader: the fuzz sends thousands of
    (some oversized) messages on the command topic, and a reader that deserialises each in Python
    falls seconds behind on a loaded host, so that it watches a graph of the past.
    """

    def __init__(self, ros_context):
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.node = Node("watcher", context=ros_context)
        self.states: list[tuple[float, int, float]] = []  # (wall s, stamp ns, heading rad)
        self.courses: list[float] = []
        self.commands: list[float] = []  # wall times of the graph's rudder commands
        for topic, callback, qos in ((T.STATE, self._on_state, 100), (T.SET_COURSE, self._on_course, T.SET_COURSE.qos.subscriber()),
                                     (T.RUDDER_COMMAND, self._on_command, 100)):
            self.node.create_subscription(topic.msg_class, topic.name, callback, qos, raw=True)
        self.ex = SingleThreadedExecutor(context=ros_context)
        self.ex.add_node(self.node)

    def _on_state(self, data: bytes) -> None:
        try:
            stamp, frame, joints = C.parse_joint_state(data)
        except C.InvalidMessage:
            return
        if not frame.startswith("gintruder") and "yaw" in joints:
            self.states.append((time.monotonic(), stamp, joints["yaw"][0]))

    def _on_course(self, data: bytes) -> None:
        try:
            self.courses.append(math.degrees(C.parse_joint_state(data, ("course",))[2]["course"][0]) % 360.0)
        except C.InvalidMessage:
            pass

    def _on_command(self, data: bytes) -> None:
        try:
            _, frame, joints = C.parse_joint_state(data)
        except C.InvalidMessage:
            return
        if frame.endswith("/base_link_frd") and list(joints) == ["rudder"]:
            self.commands.append(time.monotonic())

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.02)

    def until(self, cond, timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while not cond() and time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.02)
        assert cond(), f"timed out waiting for {what}"

    def heading_deg(self) -> float:
        return math.degrees(self.states[-1][2]) % 360


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """The whole hostile session on one graph; returns what each attack sent and what the graph did."""
    tmp = tmp_path_factory.mktemp("hostile")
    graph = LiveGraph(log_dir=tmp / "logs", vessel="ore_carrier", rtf=RTF, restart=True,
                      extra=["--sensors", "ideal"]).start()  # the true state: the autopilot reads /ship/state, which these attack
    out: dict = {"tmp": tmp}
    with client_context(graph) as context:
        watcher = Watcher(context)
        watcher.until(lambda: len(watcher.states) > 20, 60, "the graph's first states")
        # a user's order, the way ros2 topic pub --once does it with its default wait
        out["order"] = peer("order", 10.0)
        watcher.until(lambda: watcher.courses and watcher.courses[-1] == pytest.approx(10.0), 10, "the order to be taken")
        # fuzz, setpoints and commands at once, while the watcher measures the real-time factor
        fuzzers = [subprocess.Popen([*PEER, "fuzz", str(FUZZ_SETPOINTS), str(FUZZ_RATES[0])], stdout=subprocess.PIPE, text=True),
                   subprocess.Popen([*PEER, "commands", str(FUZZ_COMMANDS), str(FUZZ_RATES[1])], stdout=subprocess.PIPE, text=True)]
        for f in fuzzers:  # each says START once it is connected and publishing (their start-up is not the attack)
            while f.stdout.readline().strip() != "START":
                watcher.spin(0.05)
        first = len(watcher.states)
        while any(f.poll() is None for f in fuzzers):
            watcher.spin(0.1)
        out["fuzz_states"] = watcher.states[first:]
        out["fuzz"], out["commands"] = (json.loads(f.stdout.read().strip().splitlines()[-1]) for f in fuzzers)
        settled = lambda: abs((watcher.heading_deg() - 10.0 + 180) % 360 - 180) < 1.0 and watcher.courses[-1] == pytest.approx(10.0)  # noqa: E731
        watcher.until(settled, 30, f"the last good course (010) to be steered (heading {watcher.heading_deg():.1f}, "
                                   f"last announced {watcher.courses[-3:]})")
        out["bad_orders"] = [peer("order", value) for value in ("1e308", "2e6")]  # ros2 topic pub --once of absurd courses
        out["clock"] = peer("clock")
        out["bias"] = peer("bias", 3.0)
        out["heading_after_bias"] = watcher.heading_deg()
        out["copy"] = peer("copy", 5.0)
        watcher.spin(2.0)
        out["heading_after_copy"] = watcher.heading_deg()
        out["states"] = peer("states")
        pids = graph.children()
        rss = lambda: {r: int(next(x.split()[1] for x in open(f"/proc/{p}/status") if x.startswith("VmRSS"))) for r, p in pids.items()}  # noqa: E731
        before = rss()
        out["flood"] = peer("flood", FLOOD, 10.0)
        out["rss_growth_kib"] = {r: v - before[r] for r, v in rss().items()}
        watcher.spin(1.5)  # the flood's backlog drained: the point below is the second graph, not discovery under a flood
        # a second graph on the same domain is refused
        second = subprocess.Popen([sys.executable, "-m", "ship_bridge.bringup", "--log-dir", str(tmp / "second")], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
        try:
            _, err = second.communicate(timeout=30)
        except subprocess.TimeoutExpired:  # it started a second graph: stop it, and let the test say so
            second.send_signal(signal.SIGINT)
            _, err = second.communicate(timeout=30)
        out["second"] = (second.returncode, err)
        # the autopilot killed (restarted: the console's latched order brings it the course), then the recorder (its
        # chunks are written every second: nothing of the attacks is lost; the gap holds only the graph's own traffic)
        os.kill(graph.children()["autopilot"], signal.SIGKILL)
        killed = time.monotonic()
        back = lambda: abs((watcher.heading_deg() - 10.0 + 180) % 360 - 180) < 1.0  # noqa: E731
        watcher.until(lambda: watcher.commands and watcher.commands[-1] > killed + 1.0, 40, "the restarted autopilot's commands")
        watcher.until(back, 40, "the ship back on 010 under the restarted autopilot")
        watcher.spin(1.5)
        os.kill(graph.children()["recorder"], signal.SIGKILL)
        watcher.until(lambda: _recording_again(tmp / "logs"), 40, "the restarted recorder's first chunk")
        watcher.spin(1.5)
        out["heading_at_end"] = watcher.heading_deg()
        out["children"] = graph.children()
        out["result"] = graph.stop(timeout=60)
    return out


def _recording_again(logs: Path) -> bool:
    """The restarted recorder's file holds a finished chunk (it starts in seconds: the graph must not stop before)."""
    import warnings

    from ship_bridge.bag import LogError, TruncatedLogWarning

    for f in logs.glob("*/*_1.mcap"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TruncatedLogWarning)
            try:
                return scan_log(f).start is not None
            except LogError:
                return False
    return False


def _log(session) -> Path:
    return Path(session["result"].summary["log"])


def _alarms(session) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for _, _, m in read_messages(_log(session), [T.DIAGNOSTICS.name]):
        for name, level, _ in C.read_diagnostics(m):
            out.setdefault(name, []).append(level)
    return out


def test_no_message_killed_a_node_and_the_run_ended_cleanly(session):
    r = session["result"]
    deaths = [(f["role"], f["exit_code"]) for f in r.summary["child_failures"]]
    assert deaths == [("autopilot", -9), ("recorder", -9)], deaths  # the two the test killed, nothing else
    assert all(f["restarted"] for f in r.summary["child_failures"])
    assert r.returncode == 1 and "stopped by SIGINT" in r.stdout  # deaths make the run fail, as the README says
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    assert set(session["children"]) == {"plant", "autopilot", "recorder"}
    for pid in session["children"].values():  # Ctrl-C left no process behind
        assert not os.path.exists(f"/proc/{pid}") or open(f"/proc/{pid}/stat").read().split()[2] == "Z"


@pytest.mark.skipif(not FULL, reason="a timing, measured on the full fuzz by scripts/bench_hostile.py")
def test_the_fuzz_kept_the_graph_at_80_percent_of_its_real_time_factor(session):
    states = session["fuzz_states"]
    wall = np.array([w for w, _, _ in states])
    sim = np.array([s for _, s, _ in states]) * 1e-9
    assert wall[-1] - wall[0] > 8.0  # the fuzz lasted (10,000 setpoints at 1 kHz, 20,000 commands at 2 kHz)
    # every whole second of wall time during the fuzz: sim time advanced by at least 80 % of RTF
    edges = np.arange(wall[0], wall[-1] - 1.0, 1.0)
    rates = [np.interp(t + 1.0, wall, sim) - np.interp(t, wall, sim) for t in edges]
    print(f"real-time factor during the fuzz, per wall second: min {min(rates) / RTF:.2f}, mean {np.mean(rates) / RTF:.2f} of {RTF:g}x")
    assert min(rates) >= 0.8 * RTF, rates


def _messages(session, name: str) -> list[tuple[int, str]]:
    """``(level, message)`` of every status ``name`` in the log's /diagnostics."""
    return [(level, text) for _, _, m in read_messages(_log(session), [T.DIAGNOSTICS.name])
            for n, level, text in C.read_diagnostics(m) if n == name]


def test_every_rejection_is_counted_exactly(session):
    s = session["result"].summary
    plant = s["nodes"]["plant"]
    bias = session["bias"]["commands"]
    copies = session["copy"]["sent"]
    by_reason = plant["rejected_by_reason"]
    forged_commands = FUZZ_COMMANDS + bias + copies[T.RUDDER_COMMAND.name] + copies[T.STABILIZER_COMMAND.name]
    # every command from outside is unsigned: refused as not the graph's own before anything else is read of it, whatever
    # its frame_id or stamp; every invalid setpoint is the console's to refuse; "old": the autopilot's own answers that
    # came more than the live limit late on a loaded host (0 when idle), refused like any stale command
    assert by_reason["unauthenticated"] == forged_commands
    invalid_orders = session["fuzz"]["invalid"] + len(session["bad_orders"])
    assert by_reason["order"] == invalid_orders
    assert plant["rejected_commands"] == forged_commands + invalid_orders + by_reason.get("old", 0)
    assert s["rejected"]["plant"] == plant["rejected_commands"]


def test_every_injected_message_is_in_the_log_apart_from_the_graphs_own(session):
    s = session["result"].summary
    log = _log(session)
    info = scan_log(log)
    assert len(info.files) == 2  # the recorder was killed and restarted into the next file
    gap = s["recorder_gaps"]
    assert len(gap) == 1 and gap[0]["to_s"] > gap[0]["from_s"]
    # everything was sent while the first recorder lived (it was killed after every attack): its file holds it all
    first = info.files[0]
    sent = session["commands"]["commands"]
    bias = session["bias"]["commands"]
    copies = session["copy"]["sent"]
    refused = lambda topic: sum(1 for _ in read_raw(first, [T.REFUSED_PREFIX + topic]))  # noqa: E731
    assert refused(T.RUDDER_COMMAND.name) == sent[T.RUDDER_COMMAND.name] + copies[T.RUDDER_COMMAND.name]
    assert refused(T.STABILIZER_COMMAND.name) == sent[T.STABILIZER_COMMAND.name] + bias + copies[T.STABILIZER_COMMAND.name]
    assert refused(T.STATE.name) == copies[T.STATE.name] + session["states"]["foreign_states"] + session["states"]["forged_states"]
    assert sum(1 for _ in read_raw(first, [T.STABILIZER_COMMAND.name])) == 0  # no stabilizer in this run: nothing of the graph's
    # the graph's own channels: one autopilot command per state at its stamp, states one per period, a /clock for each
    states = [m.log_time for m in read_raw(first, [T.STATE.name])]
    assert states == sorted(set(states)) and np.all(np.diff(states) == 100_000_000)
    rudder = [m.log_time for m in read_raw(first, [T.RUDDER_COMMAND.name])]
    assert set(rudder) <= set(states) and len(rudder) == len(set(rudder))
    clocks = [m.log_time for m in read_raw(first, [T.CLOCK.name])]
    assert clocks in (states, states[:-1])  # the kill may fall between the last state and its /clock


def test_the_last_good_course_is_steered(session):
    assert session["heading_at_end"] == pytest.approx(10.0, abs=1.0)
    courses = [math.degrees(m.position[0]) for _, _, m in read_messages(_log(session), [T.SET_COURSE.name])]
    assert courses[-1] == pytest.approx(10.0)


def test_copies_of_the_graphs_frame_id_and_stamps_steer_nothing_and_are_alarmed(session):
    assert abs((session["heading_after_copy"] - 10.0 + 180) % 360 - 180) < 1.0, session["heading_after_copy"]
    alarms = _alarms(session)
    assert 2 in alarms.get("autopilot/foreign_input", [])  # the forged states
    assert "plant/foreign_input" in alarms  # the forged commands


def test_an_absurd_one_shot_order_is_refused_alarmed_and_logged(session):
    """Counted exactly (test above); the alarm, whose text names the cause of the first refusal of a burst (a changed
    text is announced at the next repetition), is in the log; the course stays."""
    texts = [text for level, text in _messages(session, "plant/rejected_input") if level]
    assert any("course setpoint" in text and "must be a finite number of degrees within +/-1e+06" in text for text in texts), texts[-3:]
    assert session["heading_at_end"] == pytest.approx(10.0, abs=1.0)


def test_a_rudder_bias_from_outside_changes_nothing(session):
    assert abs(session["heading_after_bias"] - 10.0) < 1.0
    assert "plant/rejected_input" in _alarms(session)


def test_states_of_another_graph_and_foreign_publishers_are_alarmed(session):
    alarms = _alarms(session)
    assert any(level == 2 for level in alarms.get("autopilot/foreign_input", []))
    assert any(level == 2 for level in alarms.get("autopilot/foreign_publisher", []))
    assert any(level == 2 for level in alarms.get("plant/foreign_publisher", []))  # vandals on the command topics
    assert not any(level for level in alarms.get("autopilot/gyro_timeout", []))  # no false gyro timeout under the floods


def test_a_setpoint_flood_grows_no_memory(session):
    assert max(session["rss_growth_kib"].values()) < 5_000, session["rss_growth_kib"]


def test_a_second_graph_on_the_same_domain_is_refused(session):
    """Bringup's claim on the domain: the running graph's is older, the second gives way before any node starts."""
    code, err = session["second"]
    lines = [line for line in err.strip().splitlines() if "is taken by another ship-bridge graph" in line]
    assert code == 2 and lines and "Traceback" not in err, err
    assert "ROS_DOMAIN_ID=" in lines[0], lines[0]
    assert not any((session["tmp"] / "second").glob("*/*.mcap"))  # nothing left of the refused run


def test_a_killed_recorder_leaves_a_log_every_reader_opens(session):
    from rosbags.highlevel import AnyReader

    from ship_bridge.log_check import check_metadata

    log = _log(session)
    check_metadata(log)
    with AnyReader([log]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts[T.STATE.name] > 1000 and counts[T.COURSE_ORDER.name] >= 1
    assert counts[T.REFUSED_PREFIX + T.RUDDER_COMMAND.name] > FUZZ_COMMANDS // 2
    assert "INCOMPLETE: the recorder died and was restarted" in session["result"].stdout


def test_a_killed_autopilot_is_restarted_and_its_silence_alarmed(session):
    alarms = _alarms(session)
    levels = alarms.get("plant/command_timeout/autopilot", [])
    # raised when the autopilot was killed, cleared once its restart commands again (a loaded host at 10x real
    # time can raise it again later: a command later than command_hold is a silence, and the alarm says so)
    assert 2 in levels and 0 in levels[levels.index(2):], levels
