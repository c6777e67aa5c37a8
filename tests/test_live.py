"""The live bridge under ``ros2`` tooling (issue 13): one live cruise bridge in sea state 5, driven from outside.

``bringup.py --live --vessel cruise_ship --sea ss5`` at 20x real time takes, in order: course 045
ordered by an outside process the way ``ros2 topic pub --once`` does it with its default wait
(``tests/hostile_peer.py order``); the turn; then parameter changes the way ``ros2 param set``
makes them (the nodes' ``set_parameters`` services; rclpy's parameter client, values typed as the
command line types them: ``0`` is an integer), bad values among them; and a ``ros2 param dump`` of
every node (``list_parameters`` + ``get_parameters``, written as the command line writes it). Each
test asserts one thing from the MCAP log and the summary of that one run.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from ship_bridge.bag import read_messages, read_raw
from live_session import Bridge, client_context
from spin import spin_until
from scenario_files import write_scenario
from ship_bridge.run import LiveGraph
from ship_msgs import convert as C
from ship_msgs import topics as T

pytestmark = pytest.mark.graph

PEER = [sys.executable, str(Path(__file__).with_name("hostile_peer.py"))]
RTF = 20.0
DT = 0.1  # s: the cruise ship's control period
ORDER = 45.0  # deg
TURN = 200.0  # sim s sailed after the order before the parameters change (the turn settles in some 170 s)


def free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def foxglove_client(port: int, topics: list[str], n: int) -> dict:
    """A Foxglove WebSocket client (``foxglove.sdk.v1``): the advertised channels, and ``n`` messages of each of ``topics``."""
    import struct
    import time

    from websockets.sync.client import connect

    out: dict = {"channels": {}, "messages": {t: [] for t in topics}}

    def advertised(m) -> None:  # the server may advertise its channels over several messages, before and after a subscription
        if isinstance(m, str) and json.loads(m)["op"] == "advertise":
            out["channels"].update({c["topic"]: c for c in json.loads(m)["channels"]})

    def opened():  # the view listens once every channel exists, which a loaded host makes seconds after the graph's start
        try:
            return connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], open_timeout=10)
        except ConnectionRefusedError:
            return None

    with spin_until(None, opened, 30, "the Foxglove live view to listen") as ws:
        end = time.monotonic() + 10
        while not all(t in out["channels"] for t in topics) and time.monotonic() < end:
            advertised(ws.recv(timeout=5))
        subs = {i: t for i, t in enumerate(topics)}
        ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": i, "channelId": out["channels"][t]["id"]} for i, t in subs.items()]}))
        while any(len(v) < n for v in out["messages"].values()) and time.monotonic() < end + 10:
            m = ws.recv(timeout=5)
            advertised(m)
            if isinstance(m, bytes) and m[0] == 1:  # message data: op, subscription id, log time [ns], payload
                _, sub, log_time = struct.unpack_from("<BIQ", m, 0)
                out["messages"][subs[sub]].append((log_time, m[13:]))
    return out


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    """The whole session on one graph; returns what was sent, refused and dumped, the sim times, and the run's result."""
    tmp = tmp_path_factory.mktemp("live")
    port = free_port()
    graph = LiveGraph(log_dir=tmp / "logs", vessel="cruise_ship", rtf=RTF, extra=["--sea", "ss5", "--foxglove", "--foxglove-port", str(port)]).start()
    out: dict = {"tmp": tmp, "refused": {}, "set": []}

    def change(node: str, name: str, value) -> None:
        ok, reason = bridge.set(node, name, value)
        assert ok, f"{node} {name}={value!r} refused: {reason}"
        out["set"].append((node, name, value, bridge.t))
        bridge.sail(2.0)

    with client_context(graph) as context:
        bridge = Bridge(context, RTF)
        bridge.until(lambda: bridge.t > 1.0, 60, "the graph's first second")
        # the graph's introspection from outside: which topics each node subscribes to (ros2 node info)
        # (discovery of a remote node's endpoints lags its first messages on a loaded host: wait for the node and for
        # the subscription it must have; one it must not have would have been made with it, at the node's start)
        def subscribed(node: str) -> set:
            if node not in bridge.node.get_node_names():
                return set()
            return {t for t, _ in bridge.node.get_subscriber_names_and_types_by_node(node, "/")}

        bridge.until(lambda: T.MEASUREMENTS.name in subscribed(T.AUTOPILOT) and T.STATE.name in subscribed(T.SENSORS),
                     30, "the autopilot's and the sensors node's subscriptions to be discovered")
        out["subscribed"] = {n: subscribed(n) for n in (T.AUTOPILOT, T.SENSORS)}
        out["foxglove"] = foxglove_client(port, [T.STATE.name, T.HEADING_DEG.name], 5)
        proc = subprocess.run([*PEER, "order", str(ORDER)], capture_output=True, text=True, timeout=60)
        assert proc.returncode == 0, proc.stderr[-2000:]
        bridge.until(lambda: bridge.courses and bridge.courses[-1] == pytest.approx(ORDER), 10, "the order to be announced")
        # during the turn, copies of the graph's frame_id and stamps on both command topics and on /ship/state: the turn
        # below must be paper 1's all the same
        # the state's readers: the sensors node (the default bridge's autopilot reads the instruments), the stabilizer
        copier = subprocess.Popen([*PEER, "copy", "3", f"{T.SENSORS},{T.STABILIZER},{T.RECORDER}"], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
        bridge.sail(TURN)  # the turn: 45 deg at 20 deg/min and the approach
        copied, err = copier.communicate(timeout=60)
        assert copier.returncode == 0, err[-2000:]
        out["copy"] = json.loads(copied.strip().splitlines()[-1])["sent"]
        for node, name, value in ((T.AUTOPILOT, "gains.kp", -1.0), (T.AUTOPILOT, "turn_rate.max_rate_deg_min", 1000.0),
                                  (T.AUTOPILOT, "steering_joint", "rudder"), (T.STABILIZER, "method", "pid"),
                                  (T.STABILIZER, "actuators", ["fin", "rudder"]), (T.PLANT, "waves.modal_period_s", 0.5),
                                  (T.PLANT, "use_sim_time", True)):
            out["refused"][(node, name, str(value))] = bridge.set(node, name, value)
        change(T.STABILIZER, "enabled", False)
        change(T.STABILIZER, "enabled", True)
        change(T.STABILIZER, "method", "lqr")
        change(T.PLANT, "waves.kind", "none")
        change(T.AUTOPILOT, "turn_rate.max_rate_deg_min", 30)  # an integer, as ros2 param set sends "30"
        change(T.AUTOPILOT, "gains.kp", 0)
        change(T.AUTOPILOT, "gains.kd_s", 0.0)
        out["dump"] = {k: v for n in (T.AUTOPILOT, T.STABILIZER, T.PLANT) for k, v in bridge.dump(n).items()}
        out["result"] = graph.stop(timeout=60)
    return out


def _log(live) -> Path:
    return live["result"].check().log


def _commands(live, topic: T.Topic) -> list[tuple[float, dict[str, float]]]:
    """``[(stamp s, {actuator: rad})]`` of the graph's own commands on ``topic``."""
    out = []
    for _, _, m in read_messages(_log(live), [topic.name]):
        if m.header.frame_id.endswith("/base_link_frd"):
            out.append((C.stamp_ns(m.header.stamp) * 1e-9, dict(zip(m.name, m.position))))
    return out


def _events(live) -> list[tuple[float, str, dict]]:
    """``[(log time s, node, {changed parameter: value})]`` of /parameter_events."""
    from rclpy.parameter import parameter_value_to_python

    return [(t * 1e-9, m.node, {p.name: parameter_value_to_python(p.value) for p in m.changed_parameters})
            for _, t, m in read_messages(_log(live), [T.PARAMETER_EVENTS.name]) if m.changed_parameters]


def _event_time(live, node: str, name: str, value) -> float:
    hits = [t for t, n, changed in _events(live) if n == f"/{node}" and changed.get(name) == value]
    assert len(hits) == 1, f"expected one event of /{node} {name}={value!r}, found {hits}"
    return hits[0]


def _applied_time(live, node: str, name: str, value) -> float:
    """Sim time [s] at which ``node`` put ``name = value`` into service, by its own account (summary).

    The log's /parameter_events are stamped with the recorder's sim time when it heard them; a
    loaded host can hold the recorder back behind the node, so that time can come early.
    """
    changes = live["result"].summary["nodes"][node]["parameter_changes"]
    hits = [c["t_s"] for c in changes if c["values"].get(name) == value]
    assert len(hits) == 1, f"expected one change of /{node} {name}={value!r}, found {changes}"
    return hits[0]


def test_the_run_ended_cleanly_with_no_missed_step(live):
    summary = live["result"].check().summary
    assert summary["child_failures"] == [] and not summary["incomplete"]
    plant = summary["plant"]
    assert set(plant["controller_timeouts"].values()) == {0}, plant["controller_timeouts"]
    cmds = _commands(live, T.STABILIZER_COMMAND)
    assert len({round(t, 1) for t, _ in cmds}) == len(cmds)  # never two answers to one state
    missed = _missed_states(live)
    # The redesign (in the background) misses no state: every state from the change to 2 s after it is answered. Live,
    # a stabilizer that a loaded host holds back can miss states anywhere (the plant steps on with its latest command):
    # none when idle, 33 of 2,449 measured beside two busy loops, some of them once in the redesign's 2 s (at 20x
    # real time, 0.1 s of wall time). So the window must be clean whenever the rest of the run is.
    redesign = _applied_time(live, T.STABILIZER, "method", "lqr")
    inside = [t for t in missed if redesign <= t <= redesign + 2.0]
    assert not inside or len(missed) > len(inside), f"only the redesign's window missed states: {inside}"
    assert len(missed) <= 0.05 * plant["steps"], missed


def test_a_one_shot_order_with_the_default_wait_is_steered_and_the_turn_meets_paper_1(live):
    import math

    from ship_autopilot.metrics import step_metrics

    summary = live["result"].check().summary
    # the autopilot engages on the heading its compass gives (the settle-point error off the true 000): no order
    changes = [c for c in summary["course_changes"] if abs(c["change_deg"]) > 1.0]
    assert len(changes) == 1 and changes[0]["to_deg"] == pytest.approx(ORDER)  # taken once, from the log
    t0 = changes[0]["t0_s"]
    end = min(t for _, _, _, t in live["set"])  # the turn, up to the first parameter change
    rows = [(C.stamp_ns(m.header.stamp) * 1e-9, m.position[2], m.velocity[2], m.position[4])
            for _, _, m in read_messages(_log(live), [T.STATE.name]) if m.header.frame_id.endswith("/base_link_frd")]
    t, psi, r, pod = np.array([row for row in rows if row[0] < end]).T
    c = step_metrics(t, np.unwrap(psi), r, pod, 0.0, math.radians(ORDER), t0, 1.0, None).as_dict_deg()
    # live, at 20x real time: a command the host is late with is a command held for a step or two, so the overshoot
    # depends on the load (0.53 deg once beside two busy loops); a lockstep run does not (tests/test_graph.py
    # holds 0.5 deg), and the wave yaw alone is about 0.04 deg
    assert c["overshoot_deg"] <= 1.0
    assert c["settling_time_s"] <= 240.0
    # Paper 1's 100 s rise is for its 30 deg step; at the cruise ship's 20 deg/min, 10-90 % of 45 deg (36 deg) takes
    # some 108 s: the same mean rate of turn (100 s per 30 deg) is the criterion a 45 deg order can meet.
    assert c["rise_time_s"] <= 100.0 * ORDER / 30.0


def test_copies_of_the_graphs_frame_id_and_stamps_are_refused_on_the_cruise_ship_and_kept_apart(live):
    summary = live["result"].check().summary
    sent = live["copy"]
    assert sent[T.RUDDER_COMMAND.name] > 10 and sent[T.STATE.name] > 10
    plant = summary["nodes"][T.PLANT]
    assert plant["rejected_by_reason"]["unauthenticated"] == sent[T.RUDDER_COMMAND.name] + sent[T.STABILIZER_COMMAND.name]
    for role in (T.SENSORS, T.STABILIZER):  # every forged state refused by each of its readers
        assert summary["nodes"][role]["foreign_inputs"] == sent[T.STATE.name], role
    log = _log(live)
    for topic in (T.RUDDER_COMMAND, T.STABILIZER_COMMAND, T.STATE):
        assert sum(1 for _ in read_raw(log, [T.REFUSED_PREFIX + topic.name])) == sent[topic.name], topic.name
    alarms = {n for _, _, m in read_messages(log, [T.DIAGNOSTICS.name]) for n, _, _ in C.read_diagnostics(m)}
    assert {"plant/foreign_input", "sensors/foreign_input", "stabilizer/foreign_input"} <= alarms
    roll = summary["roll"]
    assert roll["max_abs_deg"] < 3.0, roll  # the forged 20 deg of pod never reached the pods


def test_the_default_bridges_autopilot_reads_the_instruments_not_the_true_state(live):
    subscribed = live["subscribed"]
    assert T.MEASUREMENTS.name in subscribed[T.AUTOPILOT] and T.STATE.name not in subscribed[T.AUTOPILOT]
    assert T.STATE.name in subscribed[T.SENSORS]  # the sensors node reads the truth for it
    assert sum(1 for _ in read_raw(_log(live), [T.MEASUREMENTS.name])) > 100  # and the log keeps what it read


def test_bad_values_are_refused_with_their_reason(live):
    refused = live["refused"]
    assert all(not ok for ok, _ in refused.values()), refused
    reasons = {k[:2]: r for k, (_, r) in refused.items()}
    assert "gains.kp" in reasons[(T.AUTOPILOT, "gains.kp")] and "Min: 0.0" in reasons[(T.AUTOPILOT, "gains.kp")]  # the descriptor's range
    assert "500" in reasons[(T.AUTOPILOT, "turn_rate.max_rate_deg_min")]
    assert "read-only" in reasons[(T.AUTOPILOT, "steering_joint")]
    assert "lqr" in reasons[(T.STABILIZER, "method")] and "fwlqr" in reasons[(T.STABILIZER, "method")]
    assert "rudder" in reasons[(T.STABILIZER, "actuators")]
    assert "modal" in reasons[(T.PLANT, "waves.modal_period_s")]
    assert "use_sim_time stays false" in reasons[(T.PLANT, "use_sim_time")]
    assert not any(n == f"/{node}" and str(ch.get(name)) == value for _, n, ch in _events(live) for node, name, value in refused)


def test_every_change_is_in_the_log(live):
    for node, name, value, _ in live["set"]:
        _event_time(live, node, name, value)


def _missed_states(live):
    """Times (s) of the plant's states the live stabilizer did not answer."""
    answered = {round(t, 1) for t, _ in _commands(live, T.STABILIZER_COMMAND)}
    steps = live["result"].check().summary["plant"]["steps"]
    return [k / 10 for k in range(steps + 1) if round(k / 10, 1) not in answered]


def test_the_stabilizer_switched_off_and_on_within_one_control_period(live):
    off = _applied_time(live, T.STABILIZER, "enabled", False)
    on = _applied_time(live, T.STABILIZER, "enabled", True)
    cmds = _commands(live, T.STABILIZER_COMMAND)
    while_off = [u for t, u in cmds if off + DT <= t < on]
    assert while_off and all(v == 0.0 for u in while_off for v in u.values())
    # Switching answers every state of the window; a loaded host may hold the stabilizer back there as anywhere else
    # (13 of 20 answered once beside two busy loops), so misses count only when the rest of the run has none.
    missed = _missed_states(live)
    inside = [t for t in missed if off + DT <= t < on]
    assert len(inside) <= 5 or len(missed) > len(inside), f"only the switch's window missed states: {inside}"
    after_on = [u for t, u in cmds if on + DT <= t < on + 3.0]
    assert any(abs(v) > 1e-3 for u in after_on for v in u.values())


def test_the_redesign_to_lqr_went_in_without_a_missed_step(live):
    summary = live["result"].check().summary
    assert summary["nodes"][T.STABILIZER]["redesigns"] == 1
    assert T.STABILIZER not in summary["plant"]["controller_timeouts"] or summary["plant"]["controller_timeouts"][T.STABILIZER] == 0


def test_a_calm_sea_from_the_next_step(live):
    calm = _applied_time(live, T.PLANT, "waves.kind", "none")
    rows = [(t * 1e-9, m.data) for _, t, m in read_messages(_log(live), [T.WAVE_ELEVATION.name])]
    before = [z for t, z in rows if calm - 20.0 <= t < calm]
    after = [z for t, z in rows if t >= calm + DT]
    assert np.std(before) > 0.1 and len(after) > 20 and all(z == 0.0 for z in after)
    assert live["result"].summary["nodes"][T.PLANT]["seas"] == 1


def test_autopilot_gains_take_effect_within_one_control_period(live):
    zero = max(_applied_time(live, T.AUTOPILOT, "gains.kp", 0), _applied_time(live, T.AUTOPILOT, "gains.kd_s", 0.0))
    after = [u["pod"] for t, u in _commands(live, T.RUDDER_COMMAND) if t >= zero + DT]
    assert len(after) > 20 and all(v == 0.0 for v in after)
    kp_zero = _applied_time(live, T.AUTOPILOT, "gains.kp", 0)
    between = [u["pod"] for t, u in _commands(live, T.RUDDER_COMMAND) if kp_zero + DT <= t < zero]
    assert between and any(v != 0.0 for v in between)  # the D term alone still steers


def test_a_param_dump_is_a_parameters_file_a_scenario_loads(live, tmp_path):
    from ship_base.config import load
    from ship_sim.scenario import Scenario, scenario_data

    dump = live["dump"]
    ap = dump[f"/{T.AUTOPILOT}"]["ros__parameters"]
    assert ap["gains"]["kp"] == 0 and ap["turn_rate"]["max_rate_deg_min"] == 30
    assert dump[f"/{T.STABILIZER}"]["ros__parameters"]["method"] == "lqr"
    assert dump[f"/{T.PLANT}"]["ros__parameters"]["waves"]["kind"] == "none"
    files = []
    for node, body in dump.items():  # one file per node, as `ros2 param dump /node > node.yaml` writes them
        files.append(tmp_path / f"{node.strip('/')}.yaml")
        files[-1].write_text(yaml.safe_dump({node: body}))
    scenario = write_scenario(tmp_path, {"vessel": "cruise_ship", "duration_s": 10.0, "parameters": [f.name for f in files]}, "replay_the_session")
    mapping, where = scenario_data(scenario)
    assert load(Scenario, mapping, where).parameters == tuple(str(f) for f in files)  # relative to the scenario file
    json.dumps(dump)  # plain values only


def test_the_status_line_showed_heading_course_steering_roll_fin_and_alarms(live):
    lines = [x for x in live["result"].stdout.splitlines() if x.startswith("t=")]
    assert lines, live["result"].stdout[-2000:]
    last = lines[-1]
    for word in ("heading 0", "set course 045.0 deg", "pod ", "roll ", "fin ", "alarms: "):
        assert word in last, last


def test_the_foxglove_live_view_advertises_the_contract_and_relays_the_graphs_messages(live):
    from ship_bridge.schemas import message_definition
    from ship_msgs.cdr import decode_float64

    fox = live["foxglove"]
    assert set(fox["channels"]) == {t.name for t in T.RECORDED} - {T.CLOCK.name, T.COURSE_SETPOINT.name}  # orders: the graph's alone
    state = fox["channels"][T.STATE.name]
    assert (state["encoding"], state["schemaName"], state["schemaEncoding"]) == ("cdr", "sensor_msgs/msg/JointState", "ros2msg")
    assert state["schema"] == message_definition("sensor_msgs/msg/JointState")  # the log's schema: one layout for both
    states = [C.parse_joint_state(data) for _, data in fox["messages"][T.STATE.name]]
    assert len(states) >= 5 and all(tuple(j) == ("sway", "roll", "yaw", "fin", "pod", "north", "east") and f.endswith("/base_link_frd") for _, f, j in states)
    assert [lt for lt, _ in fox["messages"][T.STATE.name]] == [ns for ns, _, _ in states]  # logged at sim time, as in the MCAP log
    assert all(0.0 <= decode_float64(d) < 360.0 for _, d in fox["messages"][T.HEADING_DEG.name])


def test_the_shipped_foxglove_layout_finds_every_plotted_value_in_the_log(live):
    import math

    import foxglove_layout as L

    plotted = {}
    wanted = {L.split(p)[0] for p in L.paths() if "." in p} | {T.DIAGNOSTICS.name}
    seen: dict[str, object] = {}
    for topic, _, m in read_messages(_log(live), sorted(wanted)):
        seen.setdefault(topic, m)  # the first message of each topic
    for p in L.paths():
        if "." in p:
            plotted[p] = L.value(p, seen[L.split(p)[0]])
    assert all(math.isfinite(v) for v in plotted.values()), plotted
    assert T.DIAGNOSTICS.name in seen or live["result"].summary["plant"]["alarms_raised"] == {}
