"""A hostile or careless host: every class of attack run by outside processes against one live graph.

One live ore-carrier graph (``--restart``, 10x real time) takes, in order: a user's one-shot order,
a fuzz of 10,000 setpoints and 20,000 malformed commands, states of another graph and a forged one, absurd
one-shot orders, bad ``/clock`` messages, a rudder bias on the stabilizer's topic, copies of the graph's frame_id
and stamps on every command topic and on ``/ship/state``, a flood of 10,000 setpoints, a second bringup on the
same domain, the autopilot killed, the recorder killed. The outside
processes are plain rclpy (``tests/hostile_peer.py``). Each test below asserts one attack, from what the
session saw and from the MCAP log, the summary and ``/diagnostics`` of that one run: a refused message is
told apart in the log by what its attack sends. One graph takes them all (a bringup per attack would cost
minutes), so the session keeps an attack's failure under its name and goes on: that attack's test fails with
it, the others do not; the last few check the run as a whole.
"""

from __future__ import annotations

import functools
import json
import math
import os
import signal
import subprocess
import sys
import time
import traceback
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from ship_bridge.bag import read_messages, read_raw, scan_log
from live_session import client_context
from ship_bridge.run import LiveGraph
from ship_msgs import convert as C
from ship_msgs import topics as T
from ship_msgs.auth import words_to_bytes
from ship_msgs.cdr import CdrError, decode_tagged_joint_state
from spin import spin_until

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
#: The one-shot orders of absurd courses [deg].
BAD_ORDERS = ("1e308", "2e6")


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
        self.alarms: dict[str, int] = {}  # the latest level announced of each alarm
        for topic, callback, qos in ((T.STATE, self._on_state, 100), (T.SET_COURSE, self._on_course, T.SET_COURSE.qos.subscriber()),
                                     (T.RUDDER_COMMAND, self._on_command, 100)):
            self.node.create_subscription(topic.msg_class, topic.name, callback, qos, raw=True)
        self.node.create_subscription(T.DIAGNOSTICS.msg_class, T.DIAGNOSTICS.name, self._on_diagnostics, T.DIAGNOSTICS.qos.subscriber())
        self.ex = SingleThreadedExecutor(context=ros_context)
        self.ex.add_node(self.node)

    def _on_state(self, data: bytes) -> None:
        # The watcher has no key (bringup hands it to its children only): it takes a state as the graph's if it carries a
        # tag's words, which no attack here sends on /ship/state. (Once it took a copy's forged state, 60 deg off, as
        # the heading it ended a sail on.)
        try:
            sec, nanosec, _, names, position, _, _, effort = decode_tagged_joint_state(data)
        except CdrError:
            return
        if words_to_bytes(effort) is not None and "yaw" in names and len(position) == len(names):
            self.states.append((time.monotonic(), sec * 10**9 + nanosec, position[names.index("yaw")]))

    def _on_course(self, data: bytes) -> None:
        try:
            self.courses.append(math.degrees(C.parse_joint_state(data, ("course",))[2]["course"][0]) % 360.0)
        except C.InvalidMessage:
            pass

    def _on_diagnostics(self, msg) -> None:
        self.alarms.update((name, level) for name, level, _ in C.read_diagnostics(msg))

    def _on_command(self, data: bytes) -> None:
        try:
            _, frame, joints = C.parse_joint_state(data)
        except C.InvalidMessage:
            return
        if frame.endswith("/base_link_frd") and list(joints) == ["rudder"]:
            self.commands.append(time.monotonic())

    def until(self, cond, timeout: float, what: str) -> None:
        spin_until(self.ex.spin_once, cond, timeout, what)

    def sail(self, seconds: float) -> float:
        """Until the graph has stepped ``seconds`` of sim time past the latest state taken (after a peer that held the
        watcher up, its queue's last: a few steps ago); the heading then [deg]."""
        target = self.states[-1][1] + seconds * 1e9
        self.until(lambda: self.states[-1][1] >= target, 10 * seconds / RTF + 10, f"{seconds:g} s of sim time")
        return self.heading_deg()

    def heading_deg(self) -> float:
        return math.degrees(self.states[-1][2]) % 360


class Attacks:
    """What each attack sent and saw, by name. An attack that fails is kept with its error and the session goes on to
    the next: its test fails, the others do not (one graph takes them all: a bringup per attack would cost minutes)."""

    def __init__(self, tmp: Path):
        self.tmp = tmp
        self.out: dict[str, dict] = {}
        self.failed: dict[str, str] = {}

    @contextmanager
    def attack(self, name: str):
        record = self.out.setdefault(name, {})
        try:
            yield record
        except Exception:  # the attack's own failure: reported by its test, the session goes on
            self.failed[name] = traceback.format_exc()

    def of(self, name: str) -> dict:
        """What attack ``name`` sent and saw; the test fails with that attack's error if it failed."""
        if name in self.failed:
            pytest.fail(f"the {name} attack failed:\n{self.failed[name]}", pytrace=False)
        return self.out[name]


def _started(proc: subprocess.Popen) -> None:
    """Until a peer says START (connected and publishing: its start-up is not the attack)."""
    for line in proc.stdout:
        if line.strip() == "START":
            return
    raise AssertionError(f"the peer {proc.args[2:]} ended before it started its attack (exit code {proc.wait()})")


def _last_json(proc: subprocess.Popen) -> dict:
    out = proc.stdout.read()
    assert proc.wait() == 0, f"the peer {proc.args[2:]} failed with exit code {proc.returncode}"
    return json.loads(out.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def session(tmp_path_factory) -> Attacks:
    """The whole hostile session on one graph: each attack's outcome under its name, ``end`` the run's result."""
    attacks = Attacks(tmp_path_factory.mktemp("hostile"))
    tmp = attacks.tmp
    graph = LiveGraph(log_dir=tmp / "logs", vessel="ore_carrier", rtf=RTF, restart=True,
                      extra=["--sensors", "ideal"]).start()  # the true state: the autopilot reads /ship/state, which these attack
    with client_context(graph) as context:
        watcher = Watcher(context)
        watcher.until(lambda: len(watcher.states) > 20, 60, "the graph's first states")
        on_course = lambda: _off(watcher.heading_deg(), 10.0) < 1.0  # noqa: E731
        # the two attacks with foreign states (the states and the copy) far apart, each after the autopilot's
        # foreign_input alarm has cleared (10 s after the last): each must raise it anew, not find it still up
        clear = lambda: watcher.until(lambda: watcher.alarms.get("autopilot/foreign_input", 0) == 0, 60,  # noqa: E731
                                      "the foreign_input alarm to be clear")
        with attacks.attack("order") as out:  # a user's order, the way ros2 topic pub --once does it with its default wait
            out["sent"] = peer("order", 10.0)
            watcher.until(lambda: watcher.courses and watcher.courses[-1] == pytest.approx(10.0), 10, "the order to be taken")
            out["course"] = watcher.courses[-1]
        with attacks.attack("fuzz") as out:  # setpoints and commands at once, while the watcher measures the real-time factor
            fuzzers = [subprocess.Popen([*PEER, "fuzz", str(FUZZ_SETPOINTS), str(FUZZ_RATES[0])], stdout=subprocess.PIPE, text=True),
                       subprocess.Popen([*PEER, "commands", str(FUZZ_COMMANDS), str(FUZZ_RATES[1])], stdout=subprocess.PIPE, text=True)]
            for f in fuzzers:
                _started(f)
            first = len(watcher.states)
            watcher.until(lambda: all(f.poll() is not None for f in fuzzers), 120, "the fuzzers to finish")
            out["states"] = watcher.states[first:]
            out["setpoints"], out["commands"] = (_last_json(f) for f in fuzzers)
            settled = lambda: on_course() and watcher.courses[-1] == pytest.approx(10.0)  # noqa: E731
            watcher.until(settled, 30, f"the last good course (010) to be steered (heading {watcher.heading_deg():.1f}, "
                                       f"last announced {watcher.courses[-3:]})")
            out["course"], out["heading"] = watcher.courses[-1], watcher.heading_deg()
        with attacks.attack("states") as out:
            clear()
            out["sent"] = peer("states")
        with attacks.attack("bad_orders") as out:  # ros2 topic pub --once of absurd courses
            watcher.sail(1.0)
            start = watcher.states[-1][1]
            out["sent"] = [peer("order", value) for value in BAD_ORDERS]
            out["heading"] = watcher.sail(10.0)
            out["course"], out["window"] = watcher.courses[-1], (start, watcher.states[-1][1])
        with attacks.attack("clock") as out:
            out["sent"] = peer("clock")
        with attacks.attack("bias") as out:
            out["heading_before"] = watcher.sail(1.0)
            out["sent"] = peer("bias", 3.0)
            out["heading_after"] = watcher.sail(10.0)
        with attacks.attack("copy") as out:
            clear()
            out["heading_before"] = watcher.sail(1.0)
            out["sent"] = peer("copy", 5.0)
            out["heading_after"] = watcher.sail(20.0)
        with attacks.attack("flood") as out:
            pids = graph.children()
            rss = lambda: {r: int(next(x.split()[1] for x in open(f"/proc/{p}/status") if x.startswith("VmRSS"))) for r, p in pids.items()}  # noqa: E731
            before = rss()
            out["sent"] = peer("flood", FLOOD, 10.0)
            out["rss_growth_kib"] = {r: v - before[r] for r, v in rss().items()}
            watcher.sail(15.0)  # the flood's backlog worked through: the point below is the second graph, not discovery under a flood
        with attacks.attack("second") as out:  # a second graph on the same domain is refused
            second = subprocess.Popen([sys.executable, "-m", "ship_bridge.bringup", "--log-dir", str(tmp / "second")], stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True)
            try:
                _, err = second.communicate(timeout=30)
            except subprocess.TimeoutExpired:  # it started a second graph: stop it, and let the test say so
                second.send_signal(signal.SIGINT)
                _, err = second.communicate(timeout=30)
            out["exit"] = (second.returncode, err)
        # the autopilot killed (restarted: the console's latched order brings it the course), then the recorder (its
        # chunks are written every second: nothing of the attacks is lost; the gap holds only the graph's own traffic)
        with attacks.attack("autopilot_kill"):
            os.kill(graph.children()["autopilot"], signal.SIGKILL)
            killed = time.monotonic()
            watcher.until(lambda: watcher.commands and watcher.commands[-1] > killed + 1.0, 40, "the restarted autopilot's commands")
            watcher.until(on_course, 40, "the ship back on 010 under the restarted autopilot")
            watcher.sail(15.0)
        with attacks.attack("recorder_kill") as out:
            os.kill(graph.children()["recorder"], signal.SIGKILL)
            watcher.until(lambda: _recording_again(tmp / "logs"), 40, "the restarted recorder's first chunk")
            out["heading_at_end"] = watcher.sail(15.0)
        with attacks.attack("end") as out:
            out["children"] = graph.children()
            out["result"] = graph.stop(timeout=60)
    return attacks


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


def _result(session: Attacks):
    return session.of("end")["result"]


def _log(session: Attacks) -> Path:
    return Path(_result(session).summary["log"])


@functools.lru_cache(maxsize=2)
def _alarm_log(log: Path) -> tuple[tuple[int, str, int, str], ...]:
    """``(sim ns, name, level, message)`` of every status in the log's /diagnostics."""
    return tuple((C.stamp_ns(m.header.stamp), name, level, text) for _, _, m in read_messages(log, [T.DIAGNOSTICS.name])
                 for name, level, text in C.read_diagnostics(m))


def _alarms(session: Attacks, name: str, window: tuple[int, int] = (0, 2**63)) -> list[tuple[int, str]]:
    """``(level, message)`` of every announcement of ``name`` at a sim time within ``window`` [ns]."""
    return [(level, text) for ns, n, level, text in _alarm_log(_log(session)) if n == name and window[0] <= ns <= window[1]]


def _attack_of(topic: str, data: bytes) -> str:
    """The attack a message refused on ``topic`` came from, by what it carries (each attack sends its own kind)."""
    try:
        _, frame, joints = C.parse_joint_state(data)
    except C.InvalidMessage:
        return "fuzz"  # malformed: only the fuzz sends such
    position = {k: v[0] for k, v in joints.items()}
    if topic == T.STATE.name:
        return "states" if frame.startswith("gintruder") or position.get("yaw") == 2.0 else "copy"
    if position == {"rudder": 0.6}:
        return "bias"
    if position in ({"rudder": math.radians(35)}, {"fin": 0.0, "pod": math.radians(20)}):
        return "copy"
    return "fuzz"


@functools.lru_cache(maxsize=2)
def _evidence_in(first_file: Path) -> dict[str, dict]:
    """Per attack: its messages refused and kept on ``/refused/<topic>`` (``{topic: count}``) and their sim times [ns]."""
    out: dict[str, dict] = {}
    for topic in (T.RUDDER_COMMAND.name, T.STABILIZER_COMMAND.name, T.STATE.name):
        for m in read_raw(first_file, [T.REFUSED_PREFIX + topic]):
            e = out.setdefault(_attack_of(topic, m.data), {"counts": {}, "times": []})
            e["counts"][topic] = e["counts"].get(topic, 0) + 1
            e["times"].append(m.log_time)
    return out


def _evidence(session: Attacks, attack: str) -> tuple[dict[str, int], tuple[int, int]]:
    """What the first recorder kept of ``attack`` (everything was sent while it lived): ``{topic: refused}`` and the sim
    time window [ns] from its first refusal to 15 s after its last, when the alarms it raised are announced."""
    e = _evidence_in(scan_log(_log(session)).files[0]).get(attack, {"counts": {}, "times": [0]})
    return e["counts"], (min(e["times"]), max(e["times"]) + 15 * 10**9)


def _off(heading_deg: float, reference_deg: float) -> float:
    return abs((heading_deg - reference_deg + 180) % 360 - 180)


def test_a_one_shot_order_as_ros2_topic_pub_sends_it_is_taken(session):
    assert session.of("order")["course"] == pytest.approx(10.0)


@pytest.mark.skipif(not FULL, reason="a timing, measured on the full fuzz by scripts/bench_hostile.py")
def test_the_fuzz_kept_the_graph_at_80_percent_of_its_real_time_factor(session):
    states = session.of("fuzz")["states"]
    wall = np.array([w for w, _, _ in states])
    sim = np.array([s for _, s, _ in states]) * 1e-9
    assert wall[-1] - wall[0] > 8.0  # the fuzz lasted (10,000 setpoints at 1 kHz, 20,000 commands at 2 kHz)
    # every whole second of wall time during the fuzz: sim time advanced by at least 80 % of RTF
    edges = np.arange(wall[0], wall[-1] - 1.0, 1.0)
    rates = [np.interp(t + 1.0, wall, sim) - np.interp(t, wall, sim) for t in edges]
    print(f"real-time factor during the fuzz, per wall second: min {min(rates) / RTF:.2f}, mean {np.mean(rates) / RTF:.2f} of {RTF:g}x")
    assert min(rates) >= 0.8 * RTF, rates


def test_the_last_good_course_of_the_fuzz_is_steered(session):
    out = session.of("fuzz")
    assert out["course"] == pytest.approx(10.0) and _off(out["heading"], 10.0) < 1.0


def test_the_fuzzed_commands_are_refused_kept_as_evidence_and_their_sender_named(session):
    sent = session.of("fuzz")["commands"]["commands"]
    refused, _ = _evidence(session, "fuzz")
    assert refused == sent
    assert any("vandal_commands" in text for level, text in _alarms(session, "plant/foreign_publisher") if level == 2)


def test_an_absurd_one_shot_order_is_refused_alarmed_and_logged(session):
    """Counted exactly (the last test); the alarm, whose text names the cause of the first refusal of a burst (a changed
    text is announced at the next repetition), is in the log while they come; the course stays."""
    out = session.of("bad_orders")
    texts = [text for level, text in _alarms(session, "plant/rejected_input", out["window"]) if level]
    assert any("course setpoint" in text and "must be a finite number of degrees within +/-1e+06" in text for text in texts), texts[-3:]
    assert out["course"] == pytest.approx(10.0) and _off(out["heading"], 10.0) < 1.0


def test_bad_clocks_are_not_the_graphs_clock(session):
    """No node reads /clock; the log's /clock is the recorder's, one per state at its stamp, none of the 101 sent."""
    session.of("clock")
    first = scan_log(_log(session)).files[0]
    states = [m.log_time for m in read_raw(first, [T.STATE.name])]
    clocks = [m.log_time for m in read_raw(first, [T.CLOCK.name])]
    assert clocks in (states, states[:-1])  # the kill may fall between the last state and its /clock


def test_a_rudder_bias_from_outside_changes_nothing(session):
    out = session.of("bias")
    assert _off(out["heading_after"], out["heading_before"]) < 1.0, out
    refused, _ = _evidence(session, "bias")
    assert refused == {T.STABILIZER_COMMAND.name: out["sent"]["commands"]}
    assert any("vandal_bias" in text for level, text in _alarms(session, "plant/foreign_publisher") if level == 2)


def test_copies_of_the_graphs_frame_id_and_stamps_steer_nothing_and_are_alarmed(session):
    out = session.of("copy")
    assert _off(out["heading_after"], out["heading_before"]) < 1.0, out
    refused, window = _evidence(session, "copy")
    assert refused == out["sent"]["sent"]
    assert 2 in [level for level, _ in _alarms(session, "autopilot/foreign_input", window)]  # the forged states
    assert any(level for level, _ in _alarms(session, "plant/foreign_input", window))  # the forged commands (a warning)


def test_states_of_another_graph_and_a_forged_one_are_refused_and_alarmed(session):
    out = session.of("states")["sent"]
    refused, window = _evidence(session, "states")
    assert refused == {T.STATE.name: out["foreign_states"] + out["forged_states"]}
    assert 2 in [level for level, _ in _alarms(session, "autopilot/foreign_input", window)]
    assert T.STATE.name in out["alarm"]  # the autopilot named the peer's publisher (the peer waited to see it)


def test_a_setpoint_flood_grows_no_memory(session):
    growth = session.of("flood")["rss_growth_kib"]
    assert max(growth.values()) < 5_000, growth


def test_no_attack_raised_a_false_gyro_timeout(session):
    assert not any(level for level, _ in _alarms(session, "autopilot/gyro_timeout"))


def test_a_second_graph_on_the_same_domain_is_refused(session):
    """Bringup's claim on the domain: the running graph's is older, the second gives way before any node starts."""
    code, err = session.of("second")["exit"]
    lines = [line for line in err.strip().splitlines() if "is taken by another ship-bridge graph" in line]
    assert code == 2 and lines and "Traceback" not in err, err
    assert "ROS_DOMAIN_ID=" in lines[0], lines[0]
    assert not any((session.tmp / "second").glob("*/*.mcap"))  # nothing left of the refused run


def test_a_killed_autopilot_is_restarted_and_its_silence_alarmed(session):
    session.of("autopilot_kill")
    levels = [level for level, _ in _alarms(session, "plant/command_timeout/autopilot")]
    # raised when the autopilot was killed, cleared once its restart commands again (a loaded host at 10x real
    # time can raise it again later: a command later than command_hold is a silence, and the alarm says so)
    assert 2 in levels and 0 in levels[levels.index(2):], levels


def test_a_killed_recorder_leaves_a_log_every_reader_opens(session):
    from rosbags.highlevel import AnyReader

    from ship_bridge.log_check import check_metadata

    assert _off(session.of("recorder_kill")["heading_at_end"], 10.0) < 1.0
    log = _log(session)
    assert len(scan_log(log).files) == 2  # the recorder was killed and restarted into the next file
    gap = _result(session).summary["recorder_gaps"]
    assert len(gap) == 1 and gap[0]["to_s"] > gap[0]["from_s"]
    check_metadata(log)
    with AnyReader([log]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts[T.STATE.name] > 1000 and counts[T.COURSE_ORDER.name] >= 1 and counts[T.REFUSED_PREFIX + T.RUDDER_COMMAND.name] > 0
    assert "INCOMPLETE: the recorder died and was restarted" in _result(session).stdout


def test_no_message_killed_a_node_and_the_run_ended_cleanly(session):
    r = _result(session)
    deaths = [(f["role"], f["exit_code"]) for f in r.summary["child_failures"]]
    assert deaths == [("autopilot", -9), ("recorder", -9)], deaths  # the two the test killed, nothing else
    assert all(f["restarted"] for f in r.summary["child_failures"])
    assert r.returncode == 1 and "stopped by SIGINT" in r.stdout  # deaths make the run fail, as the README says
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    children = session.of("end")["children"]
    assert set(children) == {"plant", "autopilot", "recorder"}
    for pid in children.values():  # Ctrl-C left no process behind
        assert not os.path.exists(f"/proc/{pid}") or open(f"/proc/{pid}/stat").read().split()[2] == "Z"


def test_the_graphs_own_channels_are_whole(session):
    """One state per period, one autopilot command per state at its stamp, no stabilizer (none in this run)."""
    first = scan_log(_log(session)).files[0]
    states = [m.log_time for m in read_raw(first, [T.STATE.name])]
    assert states == sorted(set(states)) and np.all(np.diff(states) == 100_000_000)
    rudder = [m.log_time for m in read_raw(first, [T.RUDDER_COMMAND.name])]
    assert set(rudder) <= set(states) and len(rudder) == len(set(rudder))
    assert sum(1 for _ in read_raw(first, [T.STABILIZER_COMMAND.name])) == 0


def test_the_plant_counts_every_refusal_exactly(session):
    """The whole run's count (the attacks' own evidence: their tests). Every command from outside is unsigned: refused as
    not the graph's own before anything else is read of it, whatever its frame_id or stamp; every invalid setpoint (the
    fuzz's, the absurd orders; the log keeps no setpoints) is the console's to refuse; "old": the autopilot's own answers
    that came more than the live limit late on a loaded host (0 when idle), refused like any stale command."""
    s = _result(session).summary
    plant = s["nodes"]["plant"]
    by_reason = plant["rejected_by_reason"]
    first = scan_log(_log(session)).files[0]
    forged = sum(1 for t in (T.RUDDER_COMMAND.name, T.STABILIZER_COMMAND.name) for _ in read_raw(first, [T.REFUSED_PREFIX + t]))
    invalid = session.of("fuzz")["setpoints"]["invalid"] + len(session.of("bad_orders")["sent"])
    assert by_reason["unauthenticated"] == forged
    assert by_reason["order"] == invalid
    assert plant["rejected_commands"] == forged + invalid + by_reason.get("old", 0)
    assert s["rejected"]["plant"] == plant["rejected_commands"]
