"""Fault injection: what the bridge does when things go wrong, asserted from the MCAP log and /diagnostics.

Each test states the expected behaviour (the README's fault table lists the same cases):

- garbage burst (NaN/inf/absurd setpoints and commands, a command stamped in the future): rejected with an
  alarm, course kept;
- setpoint flood (1 kHz): the graph keeps stepping and memory stays flat;
- SIGKILL of the autopilot: the plant raises controller_lost, then command_timeout, and returns the
  rudder to midships; bringup reports it; with --restart the autopilot comes back on the course;
- Ctrl-C mid-run: every child exits, the log is complete and ends at the stop, nothing is left;
- bad config or flags: one clear line on stderr, exit code 2, no traceback.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from ship_bridge.bag import read_messages
from ship_bridge.run import LiveGraph, children_of
from ship_msgs import convert as C
from ship_msgs import topics as T

REPO = Path(__file__).resolve().parents[1]
BRINGUP = [sys.executable, str(REPO / "scripts" / "bringup.py")]
graph = pytest.mark.graph


def _scenario(tmp_path: Path, body: str, name: str = "fault") -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(textwrap.dedent(body))
    return path


def _wait_for(cond, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = cond()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _alarms(log: str) -> list[tuple[float, str, int]]:
    """``(sim time, name, level)`` of every alarm status in the log."""
    return [(C.stamp_ns(m.header.stamp) * 1e-9, name, level)
            for _, _, m in read_messages(log, [T.DIAGNOSTICS.name]) for name, level, _ in C.read_diagnostics(m)]


def _states(log: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    rows = [C.read_joint_state(m) for _, _, m in read_messages(log, [T.STATE.name])]
    t = np.array([ns for ns, _ in rows]) * 1e-9
    names = rows[0][1].keys()
    return t, {n: np.array([j[n][0] for _, j in rows]) for n in names}


def _orphan_segments(names: set[str]) -> set[str]:
    """DDS shared-memory segments among ``names`` that no living process maps (other graphs on the host may own some)."""
    mapped: set[str] = set()
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/maps") as f:
                mapped.update(line.rsplit("/dev/shm/", 1)[1].strip() for line in f if "/dev/shm/" in line)
        except OSError:
            continue
    segments = {n for n in names if n.startswith("fastrtps_") and not n.endswith("_el")}
    return {n for n in segments if n not in mapped and os.path.exists(f"/dev/shm/{n}")}


INJECTOR = textwrap.dedent("""
    # An outside process publishing garbage on the bridge's inputs, the way a broken console would.
    import sys, time, math, rclpy
    from std_msgs.msg import Float64
    from sensor_msgs.msg import JointState
    rclpy.init()
    node = rclpy.create_node("vandal")
    sp = node.create_publisher(Float64, "/bridge/course_setpoint", 10)
    cmd = node.create_publisher(JointState, "/autopilot/rudder_command", 10)
    end = time.monotonic() + 30
    while (sp.get_subscription_count() < 3 or cmd.get_subscription_count() < 1) and time.monotonic() < end:
        time.sleep(0.05)
    time.sleep(float(sys.argv[1]))
    mode = sys.argv[2]
    if mode == "burst":
        for value in (float("nan"), float("inf"), -float("inf"), 1e308, -5e6):
            sp.publish(Float64(data=value))
        for name, pos in ((["rudder"], [float("nan")]), (["rudder"], [1e9]), (["thruster"], [0.1]), (["rudder", "rudder"], [0.1, 0.2])):
            cmd.publish(JointState(name=name, position=pos))
        future = JointState(name=["rudder"], position=[0.3])
        future.header.stamp.sec = 1_000_000  # a valid command from the future
        cmd.publish(future)
    else:  # flood: 1 kHz of valid setpoints (the same course) for the given seconds
        t_next = time.monotonic()
        t_end = t_next + float(sys.argv[3])
        n = 0
        while t_next < t_end:
            sp.publish(Float64(data=float(sys.argv[4])))
            n += 1
            t_next += 0.001
            time.sleep(max(0.0, t_next - time.monotonic()))
        print(n)
    time.sleep(1.0)
    rclpy.shutdown()
""")


@graph
def test_garbage_burst_is_rejected_with_alarms_and_the_course_kept(tmp_path):
    """Expected: every bad value rejected (alarm rejected_input from autopilot and plant), set course stays 030,
    heading within the 10 deg off-heading limit throughout and no off-heading alarm."""
    scenario = _scenario(tmp_path, """
        vessel: ore_carrier
        duration_s: 120.0
        seed: 4
        initial_heading_deg: 30.0
        setpoints: [{time_s: 0.0, course_deg: 30.0}]
        yaw_disturbance: {std_deg_s: 0.02, correlation_time_s: 10.0}
    """)
    live = LiveGraph(log_dir=tmp_path / "logs", scenario=scenario, rtf=20).start()
    vandal = subprocess.run([sys.executable, "-c", INJECTOR, "1.0", "burst"], timeout=60, capture_output=True, text=True)
    result = live.wait(timeout=60)
    assert vandal.returncode == 0, vandal.stderr
    assert result.returncode == 0, result.stdout + result.stderr
    summary = result.summary
    log = summary["log"]
    assert summary["plant"]["rejected_commands"] == 5
    names = {name for _, name, level in _alarms(log) if level > 0}
    assert {"autopilot/rejected_input", "plant/rejected_input"} <= names
    assert "autopilot/off_heading" not in names
    courses = [m.data for _, _, m in read_messages(log, [T.SET_COURSE.name])]
    assert courses and all(c == pytest.approx(30.0) for c in courses)
    t, joints = _states(log)
    error = np.degrees(np.abs((joints["yaw"] - math.radians(30) + math.pi) % (2 * math.pi) - math.pi))
    assert error.max() < 10.0 and error[-100:].max() < 1.0


@graph
def test_setpoint_flood_neither_stalls_the_graph_nor_grows_memory(tmp_path):
    """Expected: two 5 s floods of 1 kHz setpoints; the live plant keeps stepping (>= 50 % of the sim
    time it should cover: a stall, not a loaded machine, fails this) and, once warmed up by the first flood, no node's resident memory grows by 5 MB in the second."""
    graph = LiveGraph(log_dir=tmp_path / "logs", rtf=5).start()
    try:
        pids = _wait_for(lambda: len(graph.children()) == 3 and graph.children(), 30, "the graph")
        rss = lambda: {r: int(next(l.split()[1] for l in open(f"/proc/{p}/status") if l.startswith("VmRSS"))) for r, p in pids.items()}  # noqa: E731, E741
        flood = [sys.executable, "-c", INJECTOR, "0.2", "flood", "5.0", "45.0"]
        first = int(subprocess.run(flood, capture_output=True, text=True, timeout=60).stdout.strip() or 0)
        warm = rss()
        second = int(subprocess.run(flood, capture_output=True, text=True, timeout=60).stdout.strip() or 0)
        after = rss()
        result = graph.stop(timeout=30)
    finally:
        if graph.proc.poll() is None:
            graph.proc.kill()
    assert first > 4000 and second > 4000, (first, second)  # ~1 kHz for 5 s each
    growth = {r: after[r] - warm[r] for r in after}
    assert max(growth.values()) < 5_000, f"resident memory grew during the second flood (kB): {growth}"
    plant = result.summary["plant"]
    assert plant["sim_time_s"] >= 0.5 * 5 * plant["wall_time_s"], plant  # a stall, not a slow machine, fails this


class SimClock:
    """Watches the graph's /ship/state from the test process, to act at a given sim time."""

    def __init__(self, ros_context):
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from sensor_msgs.msg import JointState

        self.node = Node("watcher", context=ros_context)
        self.stamps: list[int] = []
        self.node.create_subscription(JointState, T.STATE.name, lambda m: self.stamps.append(C.stamp_ns(m.header.stamp)), 100)
        self.ex = SingleThreadedExecutor(context=ros_context)
        self.ex.add_node(self.node)

    def wait_until(self, sim_seconds: float, timeout: float = 60.0) -> None:
        end = time.monotonic() + timeout
        while (not self.stamps or self.stamps[-1] < sim_seconds * 1e9) and time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.05)
        assert self.stamps and self.stamps[-1] >= sim_seconds * 1e9, f"the graph did not reach t={sim_seconds} s"

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()


def _killed_autopilot_run(tmp_path: Path, restart: bool, ros_context):
    scenario = _scenario(tmp_path, """
        vessel: ore_carrier
        duration_s: 400.0
        seed: 2
        initial_heading_deg: 0.0
        setpoints: [{time_s: 0.0, course_deg: 0.0}, {time_s: 30.0, course_deg: 20.0}]
    """)
    clock = SimClock(ros_context)
    graph = LiveGraph(log_dir=tmp_path / "logs", scenario=scenario, rtf=40, restart=restart).start()
    try:
        clock.wait_until(60.0)  # the turn to 020 under way
        os.kill(graph.children()["autopilot"], signal.SIGKILL)
        result = graph.wait(timeout=60)
    finally:
        if graph.proc.poll() is None:
            graph.proc.kill()
        clock.close()
    return result.returncode, result.stdout + result.stderr, result.summary


@graph
def test_killed_autopilot_raises_alarms_and_the_rudder_goes_midships(tmp_path, ros_context):
    """Expected: bringup reports the death; the plant raises command_timeout within command_hold (5 s sim) of
    the last command and returns the rudder to midships (within the 1 deg backlash); the run exits 1."""
    code, out, summary = _killed_autopilot_run(tmp_path, False, ros_context)
    assert code == 1, out
    assert [f["role"] for f in summary["child_failures"]] == ["autopilot"]
    assert "autopilot died" in out
    log = summary["log"]
    commands = [C.stamp_ns(m.header.stamp) * 1e-9 for _, _, m in read_messages(log, [T.RUDDER_COMMAND.name])]
    last_command = commands[-1]
    timeouts = [t for t, name, level in _alarms(log) if name == "plant/command_timeout/autopilot" and level == 2]
    assert timeouts and last_command < timeouts[0] <= last_command + 5.0 + 0.2
    t, joints = _states(log)
    after = t > timeouts[0] + 30.0  # servo and backlash settled
    assert after.any() and np.max(np.abs(np.degrees(joints["rudder"][after]))) <= 0.55  # half the backlash + the servo tail


@graph
def test_restarted_autopilot_picks_up_the_course_in_force(tmp_path, ros_context):
    """Expected: with --restart bringup starts a new autopilot, which gets the course in force (020) from the
    plant and brings the ship onto it; the command timeout clears."""
    code, out, summary = _killed_autopilot_run(tmp_path, True, ros_context)
    assert summary["child_failures"][0]["restarted"] is True, out
    log = summary["log"]
    courses = [m.data for _, _, m in read_messages(log, [T.SET_COURSE.name])]
    assert courses[-1] == pytest.approx(20.0) and all(c in (pytest.approx(0.0), pytest.approx(20.0)) for c in courses), courses
    t, joints = _states(log)
    assert abs(math.degrees(joints["yaw"][-1]) - 20.0) < 1.0


@graph
def test_ctrl_c_mid_run_leaves_a_complete_log_and_nothing_behind(tmp_path, ros_context):
    """Expected: SIGINT at any moment: exit 0, every child gone, no new DDS shared-memory segment left, the MCAP
    complete (summary and footer) and ending within one chunk (here < 1 s of sim time) of the stop."""
    shm_before = set(os.listdir("/dev/shm"))
    graph = subprocess.Popen([*BRINGUP, "--scenario", "course_sequence", "--log-dir", str(tmp_path / "logs"),
                              "--summary-json", str(tmp_path / "s.json")], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    clock = SimClock(ros_context)
    try:
        clock.wait_until(100.0)  # mid-run: the scenario lasts 2000 s
        pids = children_of(graph.pid)
        graph.send_signal(signal.SIGINT)
        out, _ = graph.communicate(timeout=30)
    finally:
        clock.close()
        if graph.poll() is None:
            graph.kill()
    assert len(pids) == 3
    assert graph.returncode == 0, out
    assert "stopped by SIGINT" in out
    for pid in pids.values():
        assert not os.path.exists(f"/proc/{pid}") or open(f"/proc/{pid}/stat").read().split()[2] == "Z"
    assert not _orphan_segments(set(os.listdir("/dev/shm")) - shm_before)
    summary = json.loads((tmp_path / "s.json").read_text())
    from mcap.reader import make_reader

    with open(next(Path(summary["log"]).glob("*.mcap")), "rb") as f:
        stats = make_reader(f).get_summary().statistics  # a footer and summary: the file was finished
    sim_end = summary["plant"]["sim_time_s"]
    assert 0 < sim_end < 2000.0
    assert abs(stats.message_end_time * 1e-9 - sim_end) < 1.0


@pytest.mark.parametrize(
    "args, body, expected",
    [
        (["--scenario", "no_such_scenario"], None, "unknown scenario 'no_such_scenario'; expected one of:"),
        (["--rtf", "-1"], None, "--rtf: expected a positive real-time factor, found -1.0"),
        (["--gains", "nope"], None, "unknown gain 'nope'"),
        (["--scenario", "{path}"], "vessel: ore_carrier\nduration_s: 10\nsped: 3\n", "unknown key 'sped'"),
        (["--scenario", "{path}"], "vessel: ore_carrier\nduration_s: ten\n", "duration_s: expected a positive duration in s"),
        (["--scenario", "{path}"], "vessel: ferry\nduration_s: 10\n", "unknown vessel 'ferry'"),
        (["--scenario", "{path}"], "vessel: ore_carrier\nduration_s: 10\nwaves: {kind: irregular}\n", "ore carrier of paper 1 has no waves"),
    ],
)
def test_bad_config_gives_one_clear_line_and_exit_2(tmp_path, args, body, expected):
    path = tmp_path / "bad.yaml"
    if body is not None:
        path.write_text(body)
    proc = subprocess.run([*BRINGUP, *[a.format(path=path) for a in args], "--log-dir", str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0], proc.stderr


def test_bad_flag_is_argparse_usage_and_exit_2(tmp_path):
    proc = subprocess.run([*BRINGUP, "--no-such-flag"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "unrecognized arguments: --no-such-flag" in proc.stderr and "Traceback" not in proc.stderr


def test_the_leftover_check_sees_the_segments_of_a_killed_process():
    """The Ctrl-C test's shared-memory check can fail: a SIGKILLed DDS process leaves orphans it detects."""
    before = set(os.listdir("/dev/shm"))
    code = textwrap.dedent("""
        import time, rclpy
        from std_msgs.msg import Float64
        rclpy.init()
        node = rclpy.create_node("doomed")
        pub = node.create_publisher(Float64, "/doomed", 10)
        sub = node.create_subscription(Float64, "/doomed", lambda m: None, 10)
        print("up", flush=True)
        while True:
            pub.publish(Float64(data=1.0))
            rclpy.spin_once(node, timeout_sec=0.01)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "up"
    time.sleep(1.0)
    proc.kill()
    proc.wait()
    orphans = _orphan_segments(set(os.listdir("/dev/shm")) - before)
    for name in orphans:  # clean up after ourselves
        for suffix in ("", "_el"):
            try:
                os.unlink(f"/dev/shm/{name}{suffix}")
            except FileNotFoundError:
                pass
    assert orphans
