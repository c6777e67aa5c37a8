"""Faults of the graph's own making, asserted from the MCAP log and the summary (attacks from outside: test_hostile.py).

Each test states the expected behaviour (the README's fault table lists the same cases):

- Ctrl-C mid-run: every child exits, the log is complete and ends at the stop, nothing is left;
- the plant killed: bringup reports it, the summary says the run is incomplete, exit 1;
- bad config, flags or log directory: one clear line on stderr, exit code 2, no traceback;
- Ctrl-C before the graph has started: exit 0, one line, nothing left.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from ship_bridge import shm
from ship_bridge.bag import read_messages
from ship_bridge.run import children_of
from ship_msgs import convert as C
from ship_msgs import topics as T
from scenario_files import write_scenario
from spin import spin_until

REPO = Path(__file__).resolve().parents[1]
BRINGUP = [sys.executable, str(REPO / "scripts" / "bringup.py")]
graph = pytest.mark.graph
ORE_10S = {"vessel": "ore_carrier", "duration_s": 10}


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
    return shm.stale_shm_segments(names)


def _mapped_segments(pid: int) -> set[str]:
    """The Fast DDS shared-memory segments (``fastrtps_<16 hex>``) process ``pid`` maps."""
    import re

    with open(f"/proc/{pid}/maps") as f:
        names = {line.rsplit("/dev/shm/", 1)[1].strip() for line in f if "/dev/shm/" in line}
    return {n for n in names if re.fullmatch(r"fastrtps_[0-9a-f]{16}", n)}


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
        spin_until(self.ex.spin_once, lambda: self.stamps and self.stamps[-1] >= sim_seconds * 1e9, timeout, f"the graph to reach t={sim_seconds} s")

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()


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


def _gone(pid: int) -> bool:
    try:
        return open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


@graph
def test_a_sigkilled_bringup_takes_its_nodes_with_it(tmp_path, ros_context):
    """Expected: bringup killed by SIGKILL (no handler runs): Linux ends every node, which asked for it at its start."""
    graph = subprocess.Popen([*BRINGUP, "--scenario", "course_sequence", "--log-dir", str(tmp_path / "logs")],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    clock = SimClock(ros_context)
    try:
        clock.wait_until(10.0)
        pids = children_of(graph.pid)
        graph.kill()
        graph.wait(timeout=10)
        spin_until(None, lambda: all(_gone(p) for p in pids.values()), 20, f"the nodes {sorted(pids)} to end with bringup")
    finally:
        clock.close()
        for pid in pids.values() if "pids" in locals() else ():
            if not _gone(pid):
                os.kill(pid, signal.SIGKILL)
    assert len(pids) == 3


@graph
def test_a_node_whose_bringup_has_ended_does_not_start():
    """The death signal is asked for after the fork: a bringup that ended before is caught by its pid."""
    code = "from ship_runtime.process import die_with_parent; die_with_parent(); print('started')"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                          env={**os.environ, "SHIP_BRIDGE_PARENT": "1"})  # not this interpreter's parent
    assert proc.returncode == 1 and "started" not in proc.stdout, (proc.stdout, proc.stderr)
    assert proc.stderr.strip() == "bringup (pid 1) ended before this node started"


@pytest.mark.parametrize(
    "args, body, expected",
    [
        (["--scenario", "no_such_scenario"], None, "unknown scenario 'no_such_scenario'; expected one of:"),
        (["--rtf", "-1"], None, "--rtf: expected a positive real-time factor (> 0 and <= 1000), found -1.0"),
        (["--gains", "nope"], None, "unknown gain 'nope'"),
        (["--scenario", "{path}"], {**ORE_10S, "sped": 3}, "unknown key 'sped'"),
        (["--scenario", "{path}"], {"vessel": "ore_carrier", "duration_s": "ten"}, "duration_s: expected a positive duration in s"),
        (["--scenario", "{path}"], {"vessel": "ferry", "duration_s": 10}, "unknown vessel 'ferry'"),
        (["--scenario", "{path}"], {**ORE_10S, "waves": {"kind": "irregular"}}, "ore carrier of paper 1 has no waves"),
        (["--scenario", "{path}"], {**ORE_10S, "autopilot": "{bad}"}, "off_heading_limit_deg: expected an off-heading"),
        (["--scenario", "{path}"], {"vessel": "cruise_ship", "duration_s": 10, "stabilizer": "{bad}"},
         "unknown key 'off_heading_limit_deg'; expected keys: actuators"),
        (["--scenario", "{path}"], {**ORE_10S, "controllers": ["autopilot", "stabilizer"]}, "the stabilizer has nothing to command on ore_carrier"),
        (["--log-dir", "/proc/no_such_place"], None, "--log-dir /proc/no_such_place: cannot create the run directory there"),
    ],
)
def test_bad_config_is_refused_with_what_was_expected_and_found(tmp_path, args, body, expected):
    """Bringup's checks, in-process: the plan of a run refuses it before a node starts, with one clear message."""
    import re

    from ship_base.config import ConfigError
    from ship_bridge.bringup import arguments, plan

    bad = tmp_path / "bad_settings.yaml"
    bad.write_text("off_heading_limit_deg: 90.0\n")  # beyond 30: refused as an autopilot setting, and not a stabilizer design
    path = None if body is None else write_scenario(tmp_path, {k: str(bad) if v == "{bad}" else v for k, v in body.items()}, "bad")
    log_dir = [] if "--log-dir" in args else ["--log-dir", str(tmp_path)]
    with pytest.raises(ConfigError, match=re.escape(expected)) as info:
        plan(arguments().parse_args([*[a.format(path=path) for a in args], *log_dir]))
    assert "\n" not in str(info.value)


@graph
def test_bad_config_gives_one_clear_line_and_exit_2(tmp_path):
    """The same refusal from the command line: exit 2, one line on stderr, no traceback."""
    path = write_scenario(tmp_path, {**ORE_10S, "sped": 3}, "bad")
    proc = subprocess.run([*BRINGUP, "--scenario", str(path), "--log-dir", str(tmp_path)], capture_output=True, text=True, timeout=60)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert len(lines) == 1 and "unknown key 'sped'" in lines[0], proc.stderr


@graph
def test_bad_flag_is_argparse_usage_and_exit_2(tmp_path):
    proc = subprocess.run([*BRINGUP, "--no-such-flag"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "unrecognized arguments: --no-such-flag" in proc.stderr and "Traceback" not in proc.stderr


@graph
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
    spin_until(None, lambda: _mapped_segments(proc.pid) - before, 10, "the doomed process to map a shared-memory segment of its own")
    proc.kill()
    proc.wait()
    orphans = _orphan_segments(set(os.listdir("/dev/shm")) - before)
    assert orphans
    removed = shm.clean_stale_shm(orphans, min_age_s=0.0)  # what bringup does at start (for segments over 10 s old)
    assert set(removed) >= orphans and not any(os.path.exists(f"/dev/shm/{n}") for n in removed)


def test_yaml_numbers_in_exponent_form_are_numbers(tmp_path):
    from ship_sim.scenario import load_scenario

    # PyYAML reads 1e3 as a string (YAML 1.1 wants a dot in a float), so the dump writes them plain, as a user types them
    path = write_scenario(tmp_path, {"vessel": "ore_carrier", "duration_s": "1e3", "setpoints": [{"time_s": "5e1", "course_deg": "3E1"}]}, "e")
    assert "duration_s: 1e3\n" in path.read_text() and "time_s: 5e1" in path.read_text()
    s = load_scenario(path)
    assert s.duration == 1000.0 and s.setpoints[0].time == 50.0 and s.setpoints[0].course == pytest.approx(math.radians(30))


@graph
def test_a_killed_plant_is_reported_and_the_run_incomplete(tmp_path, ros_context):
    """Expected: bringup reports the plant's death, stops the rest, and the summary says the figures cover only what was logged."""
    graph_run = subprocess.Popen([*BRINGUP, "--scenario", "course_sequence", "--log-dir", str(tmp_path / "logs"),
                                  "--summary-json", str(tmp_path / "s.json")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    clock = SimClock(ros_context)
    try:
        clock.wait_until(50.0)
        os.kill(children_of(graph_run.pid)["plant"], signal.SIGKILL)
        out, err = graph_run.communicate(timeout=30)
    finally:
        clock.close()
        if graph_run.poll() is None:
            graph_run.kill()
    assert graph_run.returncode == 1, out + err
    assert "bringup: plant died (exit code -9)" in err and "Traceback" not in err
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["plant"] is None and summary["incomplete"].startswith("the plant died at t=")
    assert "INCOMPLETE: the plant died" in out
    assert 50.0 <= summary["sim_time_logged_s"] < 2000.0


@graph
def test_ctrl_c_before_the_graph_starts_exits_0_with_one_line(tmp_path):
    proc = subprocess.Popen([*BRINGUP, "--log-dir", str(tmp_path / "logs")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # the script's first lines catch SIGINT, then SIGTERM, which Python leaves alone: caught, the script's handlers are in
    # (/proc SigCgt); the graph is seconds of imports away
    spin_until(None, lambda: _catches(proc.pid, signal.SIGTERM), 10, "bringup's script to catch SIGINT and SIGTERM")
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0 and "Traceback" not in err, err
    assert "stopped by SIGINT" in out
    assert not list((tmp_path / "logs").glob("*/*.mcap"))  # a missing logs/ globs to nothing


def _catches(pid: int, sig: signal.Signals) -> bool:
    """Process ``pid`` has a handler for ``sig`` (its ``SigCgt`` mask in /proc)."""
    with open(f"/proc/{pid}/status") as f:
        caught = int(next(line.split()[1] for line in f if line.startswith("SigCgt:")), 16)
    return bool(caught >> (sig - 1) & 1)


@pytest.mark.parametrize("flags, waves", [
    (["--vessel", "cruise_ship"], {"kind": "irregular", "significant_height_m": 3.25, "modal_period_s": 9.7, "direction_deg": 90.0}),
    (["--vessel", "cruise_ship", "--sea", "calm"], None),
    (["--vessel", "cruise_ship", "--hs", "4"], {"kind": "irregular", "significant_height_m": 4.0, "modal_period_s": 9.7, "direction_deg": 90.0}),
    (["--vessel", "ore_carrier"], None),
])
def test_a_live_run_sails_in_its_vessels_sea_unless_the_flags_say_otherwise(tmp_path, flags, waves):
    """make live: the cruise ship in paper 2's sea state 5 (its vessel file's bridge: live_sea), the ore carrier in calm water."""
    import yaml

    from ship_bridge.bringup import arguments, plan

    p = plan(arguments().parse_args(["--live", *flags, "--log-dir", str(tmp_path)]))
    assert yaml.safe_load(p.run_file.read_text())["scenario"].get("waves") == waves


def test_a_lockstep_log_that_lost_states_is_reported_incomplete():
    """A keep-last writer overwrites what a lagging recorder has not acknowledged: the summary must say so."""
    from ship_bridge.run_report import incompleteness

    plant = {"steps": 54000, "complete": True, "sim_time_s": 5400.0}
    assert incompleteness({"plant": plant, "states_logged": 54001, "duration_s": 5400.0}, lockstep=True) is None
    text = incompleteness({"plant": plant, "states_logged": 53443, "duration_s": 5400.0}, lockstep=True)
    assert text == "the log holds 53443 of the plant's 54001 states: the recorder fell behind and lost some"
    assert incompleteness({"plant": plant, "states_logged": 53443, "duration_s": 5400.0}, lockstep=False) is None  # live: none waited for
