"""Autotune on the live bridge (issue 25): the loaded ore carrier, ordered the way ``ros2 param set`` orders it.

``bringup.py --live --vessel ore_carrier_loaded`` at 80x real time takes, from the test's own ROS client (another
process than the graph's nodes; rclpy's parameter client, as the command line sets parameters):
``autotune.reversals 3`` (the shortest zigzag the identification takes, 860 s of sim time on this ship);
``autotune.run true``, followed through ``autotune.phase`` to its end; ``autotune.run true`` again and, once its zigzag
runs, ``autotune.run false`` (the abort). Each test asserts one thing from what the client saw, the MCAP log and the
summary of that one run. The J of the next 30 deg course change and paper 1's constraints on it are the ROS-free
test's (``tests/test_autotune.py``, the same core and autotune steering the plant's own vessel): live, the 400 s of
the change would double this session's wall time.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from live_session import Bridge, client_context
from ship_autopilot.retune import AutotuneSettings
from ship_autopilot.pd import PDGains, load_gains
from ship_base.units import DEG
from ship_bridge.bag import read_messages
from ship_bridge.run import LiveGraph
from ship_msgs import convert as C
from ship_msgs import topics as T

pytestmark = pytest.mark.graph

VESSEL = "ore_carrier_loaded"
RTF = 80.0
SHIPPED = load_gains("default")
ENDED = ("done", "refused", "aborted")
REPORTS = ["gains.kp", "gains.kd_s", "autotune.phase", "autotune.detail", "autotune.run", "autotune.result"]


def get(bridge: Bridge, names: list[str]) -> dict:
    """``ros2 param get /autopilot NAME`` for each of ``names``."""
    from rclpy.parameter import parameter_value_to_python

    client = bridge.clients[T.AUTOPILOT]
    bridge.until(lambda: client.services_are_ready(), 10, "the autopilot's parameter services")
    values = bridge._call(client.get_parameters(names), "get").values
    return {n: parameter_value_to_python(v) for n, v in zip(names, values)}


def until_phase(bridge: Bridge, phases, sim_seconds: float, seen: list) -> dict:
    """Poll the reports (4 times a wall second, as an operator's ``watch ros2 param get`` would) until a phase of ``phases``."""
    last = {"at": -math.inf, "values": {}}

    def reached() -> bool:
        if time.monotonic() - last["at"] >= 0.25:
            last["at"], last["values"] = time.monotonic(), get(bridge, REPORTS)
            seen.append((last["values"]["autotune.phase"], last["values"]["autotune.detail"]))
        return last["values"].get("autotune.phase") in phases

    bridge.until(reached, 10 * sim_seconds / RTF + 30, f"autotune.phase in {phases}")
    return last["values"]


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("autotune_live")
    graph = LiveGraph(log_dir=tmp / "logs", vessel=VESSEL, rtf=RTF).start()
    out: dict = {"set": {}, "seen": [], "seen_again": []}
    wall = time.monotonic()
    with client_context(graph) as context:
        bridge = Bridge(context, RTF)
        bridge.until(lambda: bridge.t > 1.0, 60, "the graph's first second")
        out["before"] = get(bridge, REPORTS)
        out["set"]["reversals"] = bridge.set(T.AUTOPILOT, "autotune.reversals", 3)
        out["set"]["phase"] = bridge.set(T.AUTOPILOT, "autotune.phase", "done")  # reported only: refused
        out["set"]["run"] = bridge.set(T.AUTOPILOT, "autotune.run", True)
        out["marks"] = [("started", time.monotonic() - wall, bridge.t)]
        out["ended"] = until_phase(bridge, ENDED, 3000.0, out["seen"])
        out["marks"].append(("ended", time.monotonic() - wall, bridge.t))
        out["set"]["again"] = bridge.set(T.AUTOPILOT, "autotune.run", True)
        until_phase(bridge, ("steadying", "zigzag"), 10.0, out["seen_again"])  # the new one reported (not the last one's end)
        until_phase(bridge, ("zigzag",) + ENDED, 300.0, out["seen_again"])
        bridge.sail(10.0)
        out["set"]["abort"] = bridge.set(T.AUTOPILOT, "autotune.run", False)
        out["aborted"] = until_phase(bridge, ENDED, 10.0, out["seen_again"])
        bridge.sail(100.0)  # steered with the gains in force, and the status line's last words
        out["marks"].append(("aborted", time.monotonic() - wall, bridge.t))
        out["result"] = graph.stop(timeout=60)
    # what the session costs (shown with -s): wall seconds and sim time at its marks
    print(f"autotune live session: {time.monotonic() - wall:.1f} s wall at {RTF:g}x real time; marks (wall s, sim s): {out['marks']}")
    return out


def _log(session):
    return session["result"].check().log


def _states(session) -> np.ndarray:
    """``(stamp s, heading rad, rate rad/s, rudder rad)`` of the graph's states, in order."""
    rows = [(C.stamp_ns(m.header.stamp) * 1e-9, m.position[0], m.velocity[0], m.position[1])
            for _, _, m in read_messages(_log(session), [T.STATE.name]) if m.header.frame_id.endswith("/base_link_frd")]
    return np.array(rows)


def _commands(session) -> dict:
    return {round(C.stamp_ns(m.header.stamp) * 1e-9, 1): m.position[0]
            for _, _, m in read_messages(_log(session), [T.RUDDER_COMMAND.name]) if m.header.frame_id.endswith("/base_link_frd")}


def _autotune_statuses(session) -> list[tuple[float, int, str]]:
    """``(stamp s, level, message)`` of ``autopilot/autotune`` on /diagnostics."""
    return [(C.stamp_ns(m.header.stamp) * 1e-9, level, text) for _, _, m in read_messages(_log(session), [T.DIAGNOSTICS.name])
            for name, level, text in C.read_diagnostics(m) if name == "autopilot/autotune"]


def _pd(gains, psi: float, r: float, course: float, limit: float = 35 * DEG) -> float:
    error = math.remainder(psi - course, 2 * math.pi)
    return min(max(-gains.kp * error - gains.kd * r, -limit), limit)


def test_the_orders_were_taken_the_reports_refused_and_the_progress_shown(session):
    s = session["set"]
    assert all(s[k] == (True, "") for k in ("reversals", "run", "again", "abort")), s
    assert not s["phase"][0] and "reported by the autopilot" in s["phase"][1]
    before = session["before"]
    assert (before["gains.kp"], before["gains.kd_s"], before["autotune.phase"], before["autotune.run"]) == (SHIPPED.kp, SHIPPED.kd, "idle", False)
    details = [d for phase, d in session["seen"] if phase == "zigzag"]
    assert "zigzag 10/10: 0 of 3 reversals" in details and "zigzag 10/10: 2 of 3 reversals" in details
    announced = [text.split(":")[0].split(" ")[0] for _, level, text in _autotune_statuses(session)]
    for phase in ("steadying", "zigzag", "identifying", "tuning", "switching", "done"):
        assert phase in announced, announced


def _new_gains(session) -> PDGains:
    e = session["ended"]
    return PDGains(kp=e["gains.kp"], kd=e["gains.kd_s"])


def test_an_abort_restores_the_gains_in_force_when_it_was_ordered(session):
    a, new = session["aborted"], _new_gains(session)
    assert a["autotune.phase"] == "aborted" and "old gains kept" in a["autotune.result"] and a["autotune.run"] is False
    assert (a["gains.kp"], a["gains.kd_s"]) == (new.kp, new.kd)  # the first autotune's, in force when the second was ordered
    states, commands = _states(session), _commands(session)
    t_zigzag = [t for t, _, text in _autotune_statuses(session) if text.startswith("zigzag")][-1]
    t_end = [t for t, _, text in _autotune_statuses(session) if text.startswith("aborted")][-1]
    zig = [commands[round(t, 1)] for t, *_ in states if t_zigzag <= t < t_end and round(t, 1) in commands]
    assert zig and all(abs(u) == pytest.approx(10 * DEG, abs=1e-12) for u in zig)  # the zigzag's orders until the abort
    after = [(t, psi, r) for t, psi, r, _ in states if t_end < t and round(t, 1) in commands]
    assert len(after) > 100 and all(commands[round(t, 1)] == pytest.approx(_pd(new, psi, r, 0.0), abs=1e-12) for t, psi, r in after)


def test_the_autotune_ends_with_new_gains_in_force(session):
    e = session["ended"]
    assert e["autotune.phase"] == "done", e
    assert e["autotune.run"] is False and e["autotune.result"].startswith("done: kp")
    assert (e["gains.kp"], e["gains.kd_s"]) != (SHIPPED.kp, SHIPPED.kd)
    assert f"kp {e['gains.kp']:.4g}" in e["autotune.result"]
    summary = session["result"].check().summary
    assert summary["nodes"][T.AUTOPILOT]["autotune"] == session["aborted"]["autotune.result"]  # the last one's, in the run's summary


def test_the_switch_was_bumpless(session):
    """At each state of the switch the blend's share s_k = (u_k - pd_old) / (pd_new - pd_old) (eq. 4 is linear in the gains);
    what the switch added to the order there, (s_k - s_k-1) |pd_new - pd_old|, is within the autotune's 0.05 deg."""
    new = _new_gains(session)
    statuses = _autotune_statuses(session)
    t0 = next(t for t, _, text in statuses if text.startswith("switching"))
    t1 = next(t for t, _, text in statuses if text.startswith("done"))
    states, commands = _states(session), _commands(session)
    s_prev, jumps = 0.0, []
    for t, psi, r, _ in states:
        if t0 <= t <= t1 and round(t, 1) in commands:
            old_u, new_u = _pd(SHIPPED, psi, r, 0.0), _pd(new, psi, r, 0.0)
            s = 1.0 if t == t1 else (commands[round(t, 1)] - old_u) / (new_u - old_u)
            jumps.append((s - s_prev) * abs(new_u - old_u))
            s_prev = s
    assert len(jumps) >= AutotuneSettings().blend_time / 0.1 and s_prev == 1.0
    assert max(jumps) <= AutotuneSettings().bump_tolerance * (1 + 1e-6), max(jumps)
    assert min(jumps) >= -1e-12


def test_the_status_line_showed_the_autotune(session):
    lines = [x for x in session["result"].stdout.splitlines() if x.startswith("t=")]
    assert any("autotune: zigzag 10/10" in x and x.endswith("alarms: autopilot/autotune (WARN)") for x in lines), lines[-5:]
    assert "autotune: aborted (abort ordered (autotune.run false)): old gains kept" in lines[-1] and lines[-1].endswith("alarms: none")
