"""Same seed, same log: two lockstep runs of one scenario give identical bytes and log times on every topic.

Run through bringup (each node its own process), so the check covers DDS delivery, the lockstep
handshake and the recorder, not just the models. Compared per topic, in file order: the order
between topics depends on which DDS reader thread delivers first and is not part of the guarantee.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import pytest

from ship_bridge.bag import load_log
from ship_bridge.run import run_scenario
from ship_msgs import topics as T
from scenario_files import write_scenario

pytestmark = pytest.mark.graph

DURATION = 20.0


def _run(tmp: Path, scenario: Path, tag: str, domain_id: int) -> Path:
    s = run_scenario(scenario, log_dir=tmp / tag, timeout=120, domain_id=domain_id).check().summary
    # a timeout holds the last command and would legitimately change the run: rule it out first
    assert s["plant"]["controller_timeouts"] == {"autopilot": 0} and s["plant"]["rejected_commands"] == 0
    return Path(s["log"])


def _per_topic(log: Path) -> dict[str, list[tuple[int, bytes]]]:
    out: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    contents = load_log(log, allow_truncated=False)
    for m in sorted(contents.messages, key=lambda m: m.log_time):  # already log-time ordered; stable
        out[m.topic].append((m.log_time, m.data))
    return dict(out)


def test_two_runs_with_one_seed_give_identical_logs(tmp_path, module_domain):
    scenario = write_scenario(tmp_path, {
        "vessel": "ore_carrier", "duration_s": DURATION, "seed": 2024, "initial_heading_deg": 340.0,
        "setpoints": [{"time_s": 0.0, "course_deg": 10.0}, {"time_s": 8.0, "course_deg": 350.0}, {"time_s": 14.0, "course_deg": 20.0}],
        "yaw_disturbance": {"std_deg_s": 0.1, "correlation_time_s": 5.0}}, "determinism")
    from concurrent.futures import ThreadPoolExecutor

    from ship_msgs.rosenv import private_domain

    # the two runs at once, on two domains: lockstep makes the log independent of what else the CPUs do
    # two domains (one graph per domain: the second bringup on one would be refused); private_domain can map a salt
    # back onto the module's own domain, so take the first that differs
    domains = (module_domain, next(d for d in map(private_domain, range(module_domain + 50, module_domain + 150)) if d != module_domain))
    with ThreadPoolExecutor(2) as pool:
        logs = list(pool.map(lambda tag, d: _run(tmp_path, scenario, tag, d), ("first", "second"), domains))
    a, b = (_per_topic(log) for log in logs)
    steps = int(DURATION / 0.1) + 1
    for topic in (T.CLOCK, T.STATE, T.RUDDER_COMMAND):
        assert len(a[topic.name]) == steps, topic.name
    for topic in (T.HEADING_DEG, T.RUDDER_DEG):  # the human edge, once per sim second
        assert len(a[topic.name]) == int(DURATION) + 1, topic.name
    assert len(a[T.COURSE_ORDER.name]) == len(a[T.SET_COURSE.name]) == 3
    assert sorted(a) == sorted(b)
    for topic in a:
        assert [t for t, _ in a[topic]] == [t for t, _ in b[topic]], f"log times differ on {topic}"
        assert [d for _, d in a[topic]] == [d for _, d in b[topic]], f"payloads differ on {topic}"
    assert len({d for _, d in a[T.RUDDER_COMMAND.name]}) > steps // 2  # the runs did steer: the comparison has content



def test_with_sensors_the_graph_steers_as_the_rosfree_loop_to_the_bit(tmp_path, module_domain):
    """With the ore carrier's instruments and the wave filter: the lockstep graph (plant, sensors node, autopilot) gives
    the rudder of :func:`ship_bridge.sensor_loop.sail` at every state, so a run with sensors repeats to the bit too."""
    import numpy as np

    from ship_bridge.bag import read_messages
    from ship_bridge.sensor_loop import Case, case_record
    from ship_msgs.convert import read_joint_state
    from ship_sensors.suite import load_suite

    mapping = dict(vessel="ore_carrier", duration_s=DURATION, seed=11, initial_heading_deg=350.0, sensors="ore_carrier",
                   setpoints=[dict(time_s=0.0, course_deg=5.0), dict(time_s=10.0, course_deg=355.0)],
                   yaw_disturbance=dict(std_deg_s=0.1, correlation_time_s=5.0))
    s = run_scenario(mapping, log_dir=tmp_path / "logs", timeout=120, domain_id=module_domain).check().summary
    assert s["plant"]["controller_timeouts"] == {"autopilot": 0} and s["plant"]["rejected_commands"] == 0
    states = [read_joint_state(m)[1] for _, _, m in read_messages(s["log"], [T.STATE.name])]
    graph = np.array([j["rudder"][0] for j in states])
    record, _ = case_record(Case(mapping, suite=load_suite("ore_carrier"), filtered=True), seed=11)
    assert graph.size == record.steering.size == int(DURATION / 0.1) + 1
    assert np.array_equal(graph, record.steering)
    assert np.ptp(graph) > 0.1  # it did steer: the comparison has content
    assert sum(1 for _ in read_messages(s["log"], [T.MEASUREMENTS.name])) == graph.size
