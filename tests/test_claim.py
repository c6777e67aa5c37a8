"""One graph per ROS domain: bringup's claim, decided before any node starts by the host's lock, and by the graph's own
discovery where discovery reaches past this host."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from ship_bridge.claim import Claim, HostLock, discovery_stays_on_host
from ship_bridge.run import BRINGUP
from ship_msgs.graph import CLAIM_PREFIX, claim_name, claims_before, parse_claim
from scenario_files import write_scenario

HERE = "h0st"


def _alive(*pids):
    return lambda pid: pid in pids


def test_a_claim_names_its_time_process_and_host_and_nothing_else_parses_as_one():
    name = claim_name(1_700_000_000_123_456_789, 4321, HERE)
    assert name.startswith(CLAIM_PREFIX) and parse_claim(name) == (1_700_000_000_123_456_789, 4321, HERE)
    for other in ("plant", "ship_bridge_claim_x_1_h", "ship_bridge_claim_1_2", "bringup_probe_12"):
        assert parse_claim(other) is None


def test_the_oldest_live_claim_wins():
    mine = claim_name(200, 20, HERE)
    older, younger = claim_name(100, 10, HERE), claim_name(300, 30, HERE)
    names = [mine, older, younger, "plant", "autopilot"]
    assert claims_before(mine, names, _alive(10, 20, 30), HERE) == [older]  # a running graph's claim is older: give way
    assert claims_before(older, names, _alive(10, 20, 30), HERE) == []  # the older one never gives way to a younger
    assert claims_before(mine, [mine, claim_name(200, 5, HERE)], _alive(5, 20), HERE) == [claim_name(200, 5, HERE)]  # a tie: pid


def test_a_stale_claim_of_this_host_does_not_count_and_another_hosts_always_does():
    mine = claim_name(200, 20, HERE)
    killed, remote = claim_name(100, 10, HERE), claim_name(150, 10, "0ther")
    assert claims_before(mine, [mine, killed], _alive(20), HERE) == []  # its process is gone (SIGKILL): its node is a ghost
    assert claims_before(mine, [mine, killed, remote], _alive(20), HERE) == [remote]  # its liveness cannot be told from here


def test_a_name_that_is_no_claim_is_refused_as_ones_own():
    with pytest.raises(ValueError, match="is not a claim's name"):
        claims_before("plant", [])


def test_the_hosts_lock_on_a_domain_is_held_once_names_its_holder_and_is_free_once_released(tmp_path):
    first = HostLock("7", tmp_path)
    second = HostLock("7", tmp_path)  # another open file description: refused as another process's would be
    assert first.held and not second.held and second.holder == str(os.getpid())
    assert HostLock("8", tmp_path).held  # another domain, another lock
    first.release()
    third = HostLock("7", tmp_path)
    assert third.held
    third.release()


def test_discovery_stays_on_this_host_only_with_the_localhost_range_and_nothing_that_widens_it():
    from ship_msgs.rosenv import configure

    assert discovery_stays_on_host({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    assert discovery_stays_on_host(configure({}))  # the project's own environment, its heartbeat profile included
    for env in ({}, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"},
                {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": "192.168.0.7"},
                {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "FASTDDS_DEFAULT_PROFILES_FILE": "/etc/dds.xml"}):
        assert not discovery_stays_on_host(env), env


def test_a_claim_refused_by_the_lock_says_so_at_once_and_makes_no_node(tmp_path):
    held = HostLock("5", tmp_path)
    claim = Claim(environ={"ROS_DOMAIN_ID": "5", "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, lock_dir=tmp_path)
    try:
        reason = claim.result()  # no discovery window, even with the range widened: the lock is certain
        assert not claim._thread.is_alive()
        assert reason.startswith("ROS_DOMAIN_ID 5 is taken by another ship-bridge graph")
        assert f"bringup pid {os.getpid()} of this host" in reason and "ROS_DOMAIN_ID=6" in reason, reason
    finally:
        claim.release()
        held.release()


@pytest.mark.graph
def test_a_sigkilled_holder_leaves_the_lock_free(tmp_path):
    code = (f"import sys, time; from ship_bridge.claim import HostLock; lock = HostLock('3', {str(tmp_path)!r}); "
            "print(lock.held, flush=True); time.sleep(60)")
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "True"
        assert not HostLock("3", tmp_path).held
    finally:
        holder.kill()
        holder.wait()
    assert HostLock("3", tmp_path).held  # the kernel released it with the process: no stale lock


def _two_at_once(tmp_path: Path, envs: list[dict], late: bool = False) -> str:
    """Two bringups of one short scenario started at the same moment: exactly one runs, the other exits 2 before any
    node, naming a free domain, and leaves no log; with ``late``, or it found the other only after its window and
    stopped its own graph then (a log, and the line says so)."""
    scenario = write_scenario(tmp_path, {"vessel": "ore_carrier", "duration_s": 5, "setpoints": [{"time_s": 0, "course_deg": 10}]}, "short")
    procs = [subprocess.Popen([*BRINGUP, "--scenario", str(scenario), "--log-dir", str(tmp_path / f"logs{i}")],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ, **env})
             for i, env in enumerate(envs)]
    results = [(p.wait(timeout=120), *p.communicate()) for p in procs]
    codes = sorted(code for code, _, _ in results)
    assert codes == [0, 2], [(c, err[-1500:]) for c, _, err in results]
    refused = next(err for code, _, err in results if code == 2)
    assert "is taken by another ship-bridge graph" in refused and "Traceback" not in refused, refused
    runs = [len(list(Path(tmp_path / f"logs{i}").glob("*/*.mcap"))) for i in range(2)]
    left = runs[[code for code, _, _ in results].index(2)]
    if late and left:
        assert "this graph stopped" in refused, refused
    else:
        assert sorted(runs) == [0, 1]  # the refused one left no log
    return refused


@pytest.mark.graph
def test_of_two_bringups_started_at_the_same_moment_exactly_one_runs(tmp_path):
    """The default: discovery on this host only, and the host's lock decides."""
    refused = _two_at_once(tmp_path, [{}, {}])
    assert "by its lock" in refused, refused


@pytest.mark.graph
def test_where_discovery_reaches_past_the_host_the_graphs_own_discovery_decides(tmp_path):
    """Each bringup with a temporary directory of its own (no lock can see the other) and a static peer (discovery
    reaches past the lock's host): after the window, the older claim runs. Beside two busy loops and two other test
    workers discovery once took longer than the window: the younger started, found the older at a later look and
    stopped (the documented late case; the lock has no such case)."""
    envs = []
    for i in range(2):
        (tmp_path / f"tmp{i}").mkdir()
        envs.append({"TMPDIR": str(tmp_path / f"tmp{i}"), "ROS_STATIC_PEERS": "127.0.0.1"})
    refused = _two_at_once(tmp_path, envs, late=True)
    assert "is older than this one's" in refused, refused
