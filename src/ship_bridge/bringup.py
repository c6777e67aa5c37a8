"""Bringup's command line: start every node as its own process, record to MCAP, stop cleanly, summarise the log.

``python scripts/bringup.py --scenario course_change_30`` runs a scenario in lockstep to its end
and prints a summary computed from the log; ``--live`` (with or without a scenario) runs the
graph in wall-clock time until Ctrl-C or the scenario's end, with one status line a second.
Ctrl-C or SIGTERM stops the plant and the controllers first and the recorder last, so the log
holds everything that was published.

Every node gets the same two things: the run file ``<log dir>/run.yaml`` (the complete scenario,
the mode and the graph's identity, :class:`ship_sim.scenario.RunSpec`) and a stats file it
writes at exit. The controllers are the contract's (:data:`ship_msgs.topics.CONTROLLERS`): a new
controller is declared there, not here.

The parts, one room each: the run's plan (:mod:`ship_bridge.planning`), the domain claim
(:mod:`ship_bridge.claim`), the process supervisor (:mod:`ship_bridge.supervisor`), the live
status node (:mod:`ship_bridge.status_node`), the stale shared memory (:mod:`ship_bridge.shm`), the
log's figures (:mod:`ship_bridge.summary`) and the run's report (:mod:`ship_bridge.run_report`).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Optional, Sequence

from ship_base.config import ConfigError
from ship_bridge.claim import Claim
from ship_bridge.nmea_io import endpoint_arg as nmea_endpoint
from ship_bridge.planning import node_args, plan, ros_args
from ship_bridge.run_report import incompleteness, json_safe, print_summary, recorder_gaps, rejections
from ship_bridge.shm import clean_stale_shm
from ship_bridge.status_node import status_loop
from ship_bridge.summary import log_metrics
from ship_bridge.supervisor import Child, Signals, Watch, start, stop
from ship_msgs import rosenv
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey
from ship_runtime.process import GATE_ENV, STARTUP_FAILURE
from ship_sim.vessel import SEA_STATES


def _read_stats(log_dir: Path) -> dict[str, Any]:
    out = {}
    for path in sorted((log_dir / "nodes").glob("*.json")):
        try:
            out[path.stem] = json.loads(path.read_text())
        except (OSError, ValueError):
            out[path.stem] = None
    return out


def arguments() -> argparse.ArgumentParser:
    """Bringup's command line (``plan(arguments().parse_args(argv))`` checks a run without starting it)."""
    parser = argparse.ArgumentParser(
        prog="bringup.py",
        description="Start the ship-bridge node graph (plant, controllers, recorder) and record an MCAP log.",
        epilog="Environment: ROS_DOMAIN_ID is respected; discovery stays on localhost unless "
        "ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise.",
    )
    parser.add_argument("--scenario", help="scenario name in config/scenarios or a path: run it in lockstep to its end")
    parser.add_argument("--seed", type=int, help="override the scenario's seed")
    parser.add_argument("--vessel", default="ore_carrier", help="vessel of a live run without --scenario (default ore_carrier)")
    parser.add_argument("--live", action="store_true", help="run the scenario in real time instead of lockstep")
    parser.add_argument("--rtf", type=float, default=1.0, help="real-time factor of live runs (default 1)")
    parser.add_argument("--gains", help="autopilot gains name or path (default: the scenario's, else the vessel's)")
    parser.add_argument("--sensors", help="the instruments the controllers read (config/sensors; ideal: the plant's true state; default: "
                        "the scenario's, else the vessel's)")
    parser.add_argument("--log-dir", type=Path, default=rosenv.DEFAULT_LOG_DIR, help="where run directories go (default logs/)")
    parser.add_argument("--summary-json", type=Path, help="also write the summary as JSON to this path")
    parser.add_argument("--restart", action="store_true", help="restart a controller that dies (up to 3 times); it picks up the course in force")
    parser.add_argument("--foxglove", action="store_true", help="live: serve the graph's topics to Foxglove (WebSocket on 127.0.0.1; "
                        "needs the foxglove extra)")
    parser.add_argument("--foxglove-port", type=int, default=8765, help="port of the Foxglove live view (default 8765; 0: any free one)")
    parser.add_argument("--nmea", type=nmea_endpoint, action="append", metavar="URL", help="also run the NMEA 0183 gateway: "
                        "udp://HOST:PORT (sentences to PORT, input on PORT+1) or tcp://HOST:PORT (a server); repeatable (docs/nmea.md)")
    sea = parser.add_argument_group("the sea and the ship (a live run's, or over a scenario's)")
    sea.add_argument("--sea", choices=["calm", *SEA_STATES], help="calm, or an ITTC sea state (Hs and the most probable modal period)")
    sea.add_argument("--hs", type=float, help="significant wave height [m] (irregular sea; default the sea state's)")
    sea.add_argument("--t0", type=float, help="modal period [s] (irregular sea; default the sea state's)")
    sea.add_argument("--wave-direction", type=float, default=90.0, help="wave direction relative to the bow [deg] (default 90: beam sea)")
    sea.add_argument("--speed-kn", type=float, help="ship speed [kn] where the model is speed dependent (the cruise ship)")
    sea.add_argument("--params", type=Path, action="append", help="a parameters file for the nodes (a ros2 param dump of one or more), "
                     "as a scenario's parameters: (repeat for several)")
    return parser


def main(argv: Sequence[str] | None = None, early_signals: Sequence[str] = ()) -> int:
    """Run bringup; ``early_signals``: SIGINT/SIGTERM caught before this module was imported (``scripts/bringup.py``)."""
    signals = Signals()
    signals.install()
    signals.caught = signals.caught or next(iter(early_signals), None)
    args = arguments().parse_args(argv)
    env = rosenv.configure(dict(os.environ))
    os.environ.update(env)
    cleaned = clean_stale_shm()  # shared memory left by processes killed earlier
    if cleaned:
        print(f"bringup: removed {len(cleaned) // 2} stale Fast DDS shared-memory segment(s) of dead processes", flush=True)
    claim = Claim()
    try:
        return _run(args, env, claim, signals)
    finally:
        claim.release()


def _run(args: argparse.Namespace, env: dict[str, str], claim: Claim, signals: Signals) -> int:
    """Bringup once the domain claim is made: plan, start, supervise, stop, summarise."""
    try:
        p = plan(args)
    except ConfigError as exc:
        print(f"bringup: {exc}", file=sys.stderr)
        return 2
    # The run's key, for the children only (ship_msgs.auth); and the gate they wait at before they create a node, opened
    # once the claim on the domain holds: the claim's discovery window overlaps the children's start-up.
    gate = Path(tempfile.mkdtemp(prefix="ship-bridge-gate-")) / "go"
    env = {**env, **LinkKey.generate().env(), GATE_ENV: str(gate)}
    key = LinkKey.from_env(env)
    scenario = p.spec.scenario
    children: list[Child] = []
    watch = Watch(env, p.log_dir, restart=args.restart)
    wall0 = time.monotonic()
    failed_start: Optional[Child] = None
    try:
        if not signals.caught:
            recorder = start(T.RECORDER, [*node_args(p, T.RECORDER), "--out", str(p.log_dir), "--file-index=0"], env)
            ctrl = [start(role, node_args(p, role), env, ros_args(p)) for role in scenario.controllers]
            ctrl += [start(T.SENSORS, node_args(p, T.SENSORS), env, ros_args(p))] if scenario.measured else []
            plant = start(T.PLANT, node_args(p, T.PLANT), env, ros_args(p))
            nmea = [start(T.NMEA, [*node_args(p, T.NMEA), *(f"--endpoint={e}" for e in args.nmea)], env)] if args.nmea else []
            children = [plant, *ctrl, *nmea, recorder]
        taken = claim.result()
        if taken:
            stop(children, signal.SIGTERM)  # still at the gate (or importing): they published nothing
            shutil.rmtree(p.log_dir, ignore_errors=True)
            print(f"bringup: {taken}", file=sys.stderr)
            children = []
            return 2
        if claim.error:
            print(f"bringup: could not claim the ROS domain ({claim.error}); starting anyway", file=sys.stderr)
        gate.touch()
        if children:
            print(f"bringup: {'live' if not p.spec.lockstep else 'scenario'} {scenario.name} ({scenario.vessel}) -> {p.log_dir}", flush=True)
        if p.spec.lockstep:
            while children and plant.alive and not signals.caught and not claim.conflict:
                failed_start = next((c for c in children if c.restarts == 0 and c.proc.poll() == STARTUP_FAILURE), None)
                if failed_start:
                    break
                watch.check(children, wall0)
                time.sleep(0.05)
        elif children:
            status_loop(p, key, children, watch, wall0, signals, claim, args.foxglove_port if args.foxglove else None)
            failed_start = failed_start or next((c for c in children if c.restarts == 0 and c.proc.poll() == STARTUP_FAILURE), None)
        if children and failed_start is None:
            watch.check(children, wall0)  # a plant that died ended the loop: report it
    finally:
        shutil.rmtree(gate.parent, ignore_errors=True)
        codes = {}  # Ctrl-C from here on only sets the flag: the children are stopped in order, the summary written
        if children:
            plant, *others = children
            codes.update(stop([plant]))
            time.sleep(0.3)  # let the last answers reach the recorder
            codes.update(stop(others[:-1]))
            codes.update(stop(others[-1:]))
    if claim.conflict and children:
        print(f"bringup: {claim.result()}: this graph stopped", file=sys.stderr)
        return 2
    if failed_start is not None:
        shutil.rmtree(p.log_dir, ignore_errors=True)  # nothing of this run was recorded
        print(f"bringup: the {failed_start.role} could not start (exit code {STARTUP_FAILURE}); see its line above", file=sys.stderr)
        return 2
    if not children:
        shutil.rmtree(p.log_dir, ignore_errors=True)  # nothing was recorded
        print(f"bringup: stopped by {signals.caught} before the graph started", flush=True)
        return 0
    wall = time.monotonic() - wall0
    nodes = _read_stats(p.log_dir)
    summary = {"scenario": scenario.name, "vessel": scenario.vessel, "seed": scenario.seed, "graph_id": p.spec.graph_id,
               "log": str(p.log_dir), "wall_time_s": wall, "interrupted": signals.caught, "exit_codes": codes,
               "child_failures": watch.events, "plant": nodes.get(T.PLANT), "nodes": nodes, "duration_s": scenario.duration}
    try:
        summary.update(log_metrics(p.log_dir, scenario, p.info, T.graph_frame(p.spec.graph_id), p.spec.lockstep))
        summary["recorder_gaps"] = recorder_gaps(p.log_dir)
    except ValueError as exc:  # an unreadable log: say so, keep the rest of the summary
        summary["log_problem"] = str(exc)
    summary["rejected"] = rejections(nodes)
    summary["incomplete"] = incompleteness(summary, p.spec.lockstep)
    print_summary(summary)
    summary = json_safe(summary)
    text = json.dumps(summary, indent=2)
    (p.log_dir / "summary.json").write_text(text)
    if args.summary_json:
        args.summary_json.write_text(text)
    ran = bool(summary["plant"] and summary["plant"]["steps"] > 0)
    return 0 if ran and not watch.events else 1  # a node that died makes the run fail, even if the plant carried on


if __name__ == "__main__":
    sys.exit(main())
