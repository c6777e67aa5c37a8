"""One graph per ROS domain: bringup's claim, decided by the graph's own discovery before any node starts."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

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


@pytest.mark.graph
def test_of_two_bringups_started_at_the_same_moment_exactly_one_runs(tmp_path):
    """Both claim at once; the younger sees the older in its first look and gives way with exit 2, before any node."""
    scenario = write_scenario(tmp_path, {"vessel": "ore_carrier", "duration_s": 20, "setpoints": [{"time_s": 0, "course_deg": 10}]}, "short")
    procs = [subprocess.Popen([*BRINGUP, "--scenario", str(scenario), "--log-dir", str(tmp_path / f"logs{i}")],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in range(2)]
    results = [(p.wait(timeout=120), *p.communicate()) for p in procs]
    codes = sorted(code for code, _, _ in results)
    assert codes == [0, 2], [(c, err[-1500:]) for c, _, err in results]
    refused = next(err for code, _, err in results if code == 2)
    assert "is taken by another ship-bridge graph" in refused and "Traceback" not in refused, refused
    runs = [list(Path(tmp_path / f"logs{i}").glob("*/*.mcap")) for i in range(2)]
    assert sorted(len(r) for r in runs) == [0, 1]  # the refused one left no log
