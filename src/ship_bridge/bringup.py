"""Bringup: start every node as its own process, record to MCAP, stop cleanly, summarise the log.

``python scripts/bringup.py --scenario course_change_30`` runs a scenario in lockstep to its end
and prints a summary computed from the log; without ``--scenario`` the graph runs live in real
time until Ctrl-C, with one status line a second. Ctrl-C or SIGTERM stops the plant and the
controllers first and the recorder last, so the log holds everything that was published.
"""

from __future__ import annotations

import argparse
import ctypes
import datetime as dt
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

from ship_bridge import rosenv
from ship_bridge.config import ConfigError, wrap_to_pi
from ship_bridge.scenario import Scenario, load_scenario
from ship_msgs import topics as T

#: Extra arguments of a restarted node: an autopilot waits for the course in force the plant re-sends.
RESTART_ARGS = {T.AUTOPILOT: ("--engage-wait", "30")}
STOP_TIMEOUT = 5.0  # wall s a child gets to exit after SIGINT before SIGKILL


def _die_with_parent() -> None:  # pragma: no cover - runs in the child between fork and exec
    """Ask Linux to SIGTERM the child if bringup itself is killed, so no node outlives it."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


@dataclass
class Child:
    """A node process started by bringup (with what it takes to start it again)."""

    role: str
    module: str
    args: tuple[str, ...]
    proc: subprocess.Popen
    restarts: int = 0
    reported: bool = False

    @property
    def alive(self) -> bool:
        return self.proc.poll() is None


def start(role: str, module: str, args: Sequence[str], env: dict[str, str]) -> Child:
    """Start ``python -m module args`` in its own session (Ctrl-C reaches bringup only)."""
    cmd = [sys.executable, "-m", module, *args]
    proc = subprocess.Popen(cmd, env=env, start_new_session=True, preexec_fn=_die_with_parent if sys.platform == "linux" else None)
    return Child(role, module, tuple(args), proc)


@dataclass
class Watch:
    """Bringup's watch over its children: report a death once, restart controllers if asked."""

    env: dict[str, str]
    restart: bool = False
    max_restarts: int = 3
    events: list[dict] = field(default_factory=list)

    def check(self, children: list[Child], t0: float) -> None:
        for i, c in enumerate(children):
            if c.alive or c.reported or c.role == T.PLANT:
                continue
            c.reported = True
            code = c.proc.returncode
            event = {"role": c.role, "exit_code": code, "wall_s": round(time.monotonic() - t0, 2), "restarted": False}
            restartable = c.role in (T.AUTOPILOT, T.STABILIZER) and self.restart and c.restarts < self.max_restarts
            print(f"bringup: {c.role} died (exit code {code}) {event['wall_s']} s into the run"
                  f"{'; restarting it' if restartable else '; the plant holds, then neutralises, its commands'}", file=sys.stderr, flush=True)
            if restartable:
                again = c.args + (RESTART_ARGS.get(c.role, ()) if not c.restarts else ())
                children[i] = start(c.role, c.module, again, self.env)
                children[i].restarts = c.restarts + 1
                event["restarted"] = True
            self.events.append(event)


def stop(children: Sequence[Child]) -> dict[str, int]:
    """SIGINT each child, wait up to STOP_TIMEOUT, SIGKILL what remains; return exit codes."""
    for c in children:
        if c.alive:
            c.proc.send_signal(signal.SIGINT)
    deadline = time.monotonic() + STOP_TIMEOUT
    codes = {}
    for c in children:
        try:
            codes[c.role] = c.proc.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            c.proc.kill()
            codes[c.role] = c.proc.wait()
    return codes


class _Stop(Exception):
    pass


def _raise_stop(signum, frame):
    raise _Stop(signal.Signals(signum).name)


def log_metrics(log: Path, scenario: Scenario) -> dict:
    """What the log says about the run: step metrics and J of each course change; roll where modelled."""
    import numpy as np

    from ship_autopilot.metrics import step_metrics
    from ship_bridge.bag import read_messages
    from ship_msgs.convert import read_joint_state
    from ship_sim.vessel import load_vessel

    vessel = load_vessel(scenario.vessel, scenario.vessel_context())
    steer = vessel.steering_joint
    rows = []
    for _, _, msg in read_messages(log, [T.STATE.name]):
        ns, joints = read_joint_state(msg)
        if tuple(joints) != vessel.joint_names:
            continue  # not this plant's (another graph on the same ROS domain): the recorder keeps it, the metrics do not
        rows.append((ns * 1e-9, joints["yaw"][0], joints["yaw"][1], joints[steer][0], joints.get("roll", (np.nan,))[0]))
    if len(rows) < 2:
        return {"course_changes": [], "roll": None}
    t, heading, rate, steering, roll = np.array(rows).T
    heading = np.unwrap(heading)
    changes = []
    previous = scenario.initial_heading
    events = list(scenario.setpoints)
    for i, ev in enumerate(events):
        end = events[i + 1].time if i + 1 < len(events) else t[-1] + 1.0
        mask = (t >= ev.time) & (t < end)
        change = float(wrap_to_pi(ev.course - previous))
        entry = {"t0_s": ev.time, "from_deg": math.degrees(previous) % 360, "to_deg": math.degrees(ev.course) % 360,
                 "change_deg": math.degrees(change)}
        if abs(change) > 1e-9 and mask.sum() > 2:
            m = step_metrics(t[mask], heading[mask], rate[mask], steering[mask], previous, ev.course, ev.time,
                             vessel.time_scale, vessel.energy_loss)
            entry.update(m.as_dict_deg())
        changes.append(entry)
        previous = ev.course
    roll_stats = None
    if not np.all(np.isnan(roll)):
        half = t >= t[-1] / 2
        roll_stats = {"rms_deg": float(np.degrees(np.sqrt(np.mean(roll**2)))), "max_abs_deg": float(np.degrees(np.max(np.abs(roll)))),
                      "rms_second_half_deg": float(np.degrees(np.sqrt(np.mean(roll[half] ** 2))))}
    return {"course_changes": changes, "roll": roll_stats}


def _finite_or_none(obj):
    """JSON has no NaN or inf: a metric that does not exist (J of the cruise ship) or was never reached is null."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite_or_none(v) for v in obj]
    return obj


def _status_loop(children: list[Child], watch: Watch, t0: float) -> None:
    """Live mode: one status line a second from the graph's own topics, until Ctrl-C or the plant ends."""
    import rclpy
    from rclpy.node import Node

    from ship_msgs.convert import read_joint_state

    state = {"t": 0.0, "heading": float("nan"), "rudder": float("nan"), "course": float("nan")}

    def on_state(msg):
        ns, joints = read_joint_state(msg)
        state["t"] = ns * 1e-9
        state["heading"] = math.degrees(joints["yaw"][0]) % 360
        state["rudder"] = math.degrees(joints.get("rudder", joints.get("pod", (math.nan, 0)))[0])

    def on_course(msg):
        state["course"] = msg.data

    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)  # bringup's own handlers stop the graph in order
    try:
        node = Node("bridge_status")
        node.create_subscription(T.STATE.msg_class, T.STATE.name, on_state, T.STATE.qos.subscriber())
        node.create_subscription(T.SET_COURSE.msg_class, T.SET_COURSE.name, on_course, T.SET_COURSE.qos.subscriber())
        next_line = time.monotonic() + 1.0
        while children[0].alive:
            rclpy.spin_once(node, timeout_sec=0.1)
            watch.check(children, t0)
            if time.monotonic() >= next_line:
                next_line += 1.0
                print(f"t={state['t']:8.1f} s  heading {state['heading']:6.1f} deg  set course {state['course']:6.1f} deg  "
                      f"rudder {state['rudder']:+6.1f} deg", flush=True)
    finally:
        rclpy.try_shutdown()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="bringup.py",
        description="Start the ship-bridge node graph (plant, controllers, recorder) and record an MCAP log.",
        epilog="Environment: ROS_DOMAIN_ID is respected; discovery stays on localhost unless "
        "ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise.",
    )
    parser.add_argument("--scenario", help="scenario name in config/scenarios or a path: run it in lockstep to its end")
    parser.add_argument("--seed", type=int, help="override the scenario's seed")
    parser.add_argument("--vessel", default="ore_carrier", help="vessel for a live run without --scenario (default ore_carrier)")
    parser.add_argument("--live", action="store_true", help="run the scenario in real time instead of lockstep")
    parser.add_argument("--rtf", type=float, default=1.0, help="real-time factor of live runs (default 1)")
    parser.add_argument("--gains", help="autopilot gains name or path (default: the scenario's, else 'default')")
    parser.add_argument("--log-dir", type=Path, default=rosenv.REPO_ROOT / "logs", help="where run directories go (default logs/)")
    parser.add_argument("--summary-json", type=Path, help="also write the summary as JSON to this path")
    parser.add_argument("--restart", action="store_true", help="restart a controller that dies (up to 3 times); it picks up the course in force")
    args = parser.parse_args(argv)

    env = rosenv.configure(dict(os.environ))
    os.environ.update(env)
    try:
        if args.rtf <= 0 or not math.isfinite(args.rtf):
            raise ConfigError(f"--rtf: expected a positive real-time factor, found {args.rtf}")
        scenario = load_scenario(args.scenario, seed=args.seed) if args.scenario else None
        vessel = scenario.vessel if scenario else args.vessel
        gains = args.gains or (scenario.gains if scenario else "default")
        from ship_autopilot.pd import load_gains
        from ship_sim.vessel import VesselContext, load_vessel

        load_gains(gains)
        load_vessel(vessel, scenario.vessel_context() if scenario else VesselContext())
    except ConfigError as exc:
        print(f"bringup: {exc}", file=sys.stderr)
        return 2

    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    run_name = f"{scenario.name if scenario else 'live_' + vessel}_{stamp}"
    log_dir = args.log_dir / run_name
    n = 1
    while log_dir.exists():
        n += 1
        log_dir = args.log_dir / f"{run_name}-{n}"
    args.log_dir.mkdir(parents=True, exist_ok=True)
    controllers = tuple(scenario.controllers) if scenario else (T.AUTOPILOT,)
    fd, name = tempfile.mkstemp(prefix="plant-", suffix=".json")
    os.close(fd)
    plant_summary = Path(name)

    signal.signal(signal.SIGINT, _raise_stop)
    signal.signal(signal.SIGTERM, _raise_stop)
    children: list[Child] = []
    watch = Watch(env, restart=args.restart)
    interrupted: Optional[str] = None
    wall0 = time.monotonic()
    try:
        recorder = start(T.RECORDER, "ship_bridge.recorder", ["--out", str(log_dir)], env)
        ctrl = []
        if T.AUTOPILOT in controllers:
            ap_args = ["--vessel", vessel, "--gains", gains, "--config", scenario.autopilot if scenario else "default", "--wait-subscribers", "2"]
            ap_args += ["--speed-kn", str(scenario.speed_kn)] if scenario and scenario.speed_kn is not None else []
            ctrl.append(start(T.AUTOPILOT, "ship_autopilot.node", ap_args, env))
        if T.STABILIZER in controllers:
            speed = ["--speed-kn", str(scenario.speed_kn)] if scenario and scenario.speed_kn is not None else []
            design = scenario.stabilizer if scenario else "default"
            shared = ["--with-autopilot"] if T.AUTOPILOT in controllers else []
            ctrl.append(start(T.STABILIZER, "roll_stabilizer.node", ["--vessel", vessel, *speed, "--design", design, *shared, "--wait-subscribers", "2"], env))
        plant_args = ["--subscribers", str(len(controllers) + 1), "--summary", str(plant_summary)]
        if scenario:
            plant_args += ["--scenario", args.scenario] + (["--seed", str(args.seed)] if args.seed is not None else [])
            plant_args += ["--live", "--rtf", str(args.rtf)] if args.live else []
        else:
            plant_args += ["--vessel", vessel, "--rtf", str(args.rtf)]
        plant = start(T.PLANT, "ship_sim.node", plant_args, env)
        children = [plant, *ctrl, recorder]
        print(f"bringup: {'scenario ' + scenario.name if scenario else 'live ' + vessel} -> {log_dir}", flush=True)
        if scenario and not args.live:
            while plant.alive:
                watch.check(children, wall0)
                time.sleep(0.05)
        else:
            _status_loop(children, watch, wall0)
    except _Stop as exc:
        interrupted = str(exc)
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not leave orphans
        codes = {}
        if children:
            plant, *others = children
            codes.update(stop([plant]))
            time.sleep(0.3)  # let the last answers reach the recorder
            codes.update(stop(others[:-1]))
            codes.update(stop(others[-1:]))
        signal.signal(signal.SIGINT, signal.SIG_DFL)
    wall = time.monotonic() - wall0

    summary = {"scenario": scenario.name if scenario else None, "vessel": vessel, "seed": scenario.seed if scenario else None,
               "log": str(log_dir), "wall_time_s": wall, "interrupted": interrupted, "exit_codes": codes,
               "child_failures": watch.events}
    try:
        summary["plant"] = json.loads(plant_summary.read_text())
    except (OSError, ValueError):
        summary["plant"] = None
    finally:
        plant_summary.unlink(missing_ok=True)
    if scenario:
        summary["duration_s"] = scenario.duration
        summary.update(log_metrics(log_dir, scenario))
    print_summary(summary)
    summary = _finite_or_none(summary)
    (log_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    if args.summary_json:
        args.summary_json.write_text(json.dumps(summary, indent=2))
    ran = not scenario or bool(summary["plant"] and summary["plant"]["steps"] > 0)
    return 0 if ran and not watch.events else 1  # a node that died makes the run fail, even if the plant carried on


def print_summary(summary: dict) -> None:
    """Human-readable summary (degrees and seconds)."""
    p = summary.get("plant") or {}
    print("\n== ship-bridge run summary")
    print(f"scenario {summary['scenario']}  vessel {summary['vessel']}  seed {summary['seed']}")
    if p:
        rtf = p.get("real_time_factor")
        print(f"{p['mode']}: {p['steps']} steps, {p['sim_time_s']:.1f} s sim in {p['wall_time_s']:.1f} s wall"
              f"{f' ({rtf:.0f}x real time)' if rtf else ''}; controller timeouts {p['controller_timeouts']}, "
              f"rejected commands {p['rejected_commands']}")
    if summary.get("interrupted"):
        print(f"stopped by {summary['interrupted']}")
    for f in summary.get("child_failures", []):
        print(f"{f['role']} died (exit code {f['exit_code']}) {f['wall_s']} s into the run{', restarted' if f['restarted'] else ''}")
    alarms = (p or {}).get("alarms_raised")
    if alarms:
        print(f"plant alarms raised: {alarms}")
    for c in summary.get("course_changes", []):
        if "rise_time_s" in c:
            j = f", J {c['energy_loss_J']:.4f}" if math.isfinite(c["energy_loss_J"]) else ""
            print(f"course {c['from_deg']:.1f} -> {c['to_deg']:.1f} deg at t={c['t0_s']:.0f} s: overshoot {c['overshoot_deg']:.2f} deg, "
                  f"rise (10-90 %) {c['rise_time_s']:.1f} s, settling (2 %) {c['settling_time_s']:.1f} s, "
                  f"e_ss {c['steady_state_error_deg']:+.3f} deg{j}")
    roll = summary.get("roll")
    if roll:
        print(f"roll: RMS {roll['rms_deg']:.2f} deg (second half {roll['rms_second_half_deg']:.2f} deg), max {roll['max_abs_deg']:.2f} deg")
    print(f"log: {summary['log']}")
