"""Bringup: start every node as its own process, record to MCAP, stop cleanly, summarise the log.

``python scripts/bringup.py --scenario course_change_30`` runs a scenario in lockstep to its end
and prints a summary computed from the log; ``--live`` (with or without a scenario) runs the
graph in wall-clock time until Ctrl-C or the scenario's end, with one status line a second.
Ctrl-C or SIGTERM stops the plant and the controllers first and the recorder last, so the log
holds everything that was published.

Every node gets the same two things: the run file ``<log dir>/run.yaml`` (the complete scenario,
the mode and the graph's identity, :class:`ship_sim.scenario.RunSpec`) and a stats file it
writes at exit. The controllers are the contract's (:data:`ship_msgs.topics.CONTROLLERS`): a new
controller is declared there, not here.
"""

from __future__ import annotations

import argparse
import ctypes
import datetime as dt
import hashlib
import json
import math
import os
import secrets
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Sequence

from ship_base.config import ConfigError
from ship_bridge.summary import _finite_or_none, incompleteness, log_metrics, print_summary, recorder_gaps, rejections
from ship_msgs import rosenv
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey
from ship_sim.vessel import SEA_STATES

STOP_TIMEOUT = 5.0  # wall s a child gets to exit after SIGINT before SIGKILL
STARTUP_FAILURE = 2  # exit code of a node that cannot start (bad configuration)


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
    ros_args: tuple[str, ...] = ()
    restarts: int = 0
    reported: bool = False

    @property
    def alive(self) -> bool:
        return self.proc.poll() is None


def start(role: str, module: str, args: Sequence[str], env: dict[str, str], ros_args: Sequence[str] = ()) -> Child:
    """Start ``python -m module args [--ros-args ros_args]`` in its own session (Ctrl-C reaches bringup only)."""
    cmd = [sys.executable, "-m", module, *args, *(["--ros-args", *ros_args] if ros_args else [])]
    proc = subprocess.Popen(cmd, env=env, start_new_session=True, preexec_fn=_die_with_parent if sys.platform == "linux" else None)
    return Child(role, module, tuple(args), proc, tuple(ros_args))


@dataclass
class Watch:
    """Bringup's watch over its children: report a death once; restart controllers if asked, the recorder always.

    A dead recorder's truncated file is recovered (:func:`ship_bridge.bag.reindex`) and a new
    recorder writes the next file of the same bag; the gap between the two files is reported in
    the summary. A dead plant ends the run, reported as incomplete.
    """

    env: dict[str, str]
    log_dir: Path
    restart: bool = False
    max_restarts: int = 3
    events: list[dict] = field(default_factory=list)

    def check(self, children: list[Child], t0: float) -> None:
        for i, c in enumerate(children):
            if c.alive or c.reported:
                continue
            code = c.proc.returncode
            if c.role == T.PLANT and code == 0:
                continue  # the end of the run
            c.reported = True
            event = {"role": c.role, "exit_code": code, "wall_s": round(time.monotonic() - t0, 2), "restarted": False}
            if c.role == T.RECORDER:
                restartable = c.restarts < self.max_restarts
                then = "; recovering its file and recording on into the next one" if restartable else ""
            elif c.role in T.CONTROLLERS:
                restartable = self.restart and c.restarts < self.max_restarts
                then = "; restarting it" if restartable else "; the plant holds, then neutralises, its commands"
            else:
                restartable, then = False, "; the run is incomplete"
            print(f"bringup: {c.role} died (exit code {code}) {event['wall_s']} s into the run{then}", file=sys.stderr, flush=True)
            if restartable:
                children[i] = self._restart(c)
                event["restarted"] = True
            self.events.append(event)

    def _restart(self, c: Child) -> Child:
        args = list(c.args)
        if c.role == T.RECORDER:
            from ship_bridge.bag import LogError, reindex

            try:
                reindex(self.log_dir)
            except LogError as exc:
                print(f"bringup: the recorder's file could not be recovered: {exc}", file=sys.stderr, flush=True)
            index = c.restarts + 1
            args = [a.replace(f"{T.RECORDER}.json", f"{T.RECORDER}-{index}.json") for a in args if not a.startswith("--file-index=")]
            args.append(f"--file-index={index}")
        elif "--restarted" not in args:
            args.append("--restarted")
        child = start(c.role, c.module, args, self.env, c.ros_args)
        child.restarts = c.restarts + 1
        return child


def stop(children: Sequence[Child], how: signal.Signals = signal.SIGINT) -> dict[str, int]:
    """Signal each child (SIGINT: finish cleanly), wait up to STOP_TIMEOUT, SIGKILL what remains; return exit codes.

    SIGTERM for children that are still starting (a refused graph's, at the gate): Python's default action ends them
    without the traceback a KeyboardInterrupt in the middle of their imports would print.
    """
    for c in children:
        if c.alive:
            c.proc.send_signal(how)
    deadline = time.monotonic() + STOP_TIMEOUT
    codes = {}
    for c in children:
        try:
            codes[c.role] = c.proc.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            c.proc.kill()
            codes[c.role] = c.proc.wait()
    return codes


class Signals:
    """SIGINT/SIGTERM set a flag that bringup's loops check (a handler that raised inside rclpy's C++
    code turned into a pybind11 RuntimeError and a traceback)."""

    def __init__(self) -> None:
        self.caught: Optional[str] = None

    def _handler(self, signum, frame) -> None:
        self.caught = self.caught or signal.Signals(signum).name

    def install(self) -> None:
        signal.signal(signal.SIGINT, self._handler)
        signal.signal(signal.SIGTERM, self._handler)


def _status_loop(p: Plan, key: LinkKey, children: list[Child], watch: Watch, t0: float, signals: Signals, claim: "Claim",
                 foxglove_port: Optional[int] = None) -> None:
    """Live mode: one status line a second (:class:`ship_bridge.status.StatusBoard`), until Ctrl-C, the plant's end or a
    conflict of the domain claim. The board shows only the graph's own signed states and announcements.

    ``foxglove_port``: also serve the graph's topics to Foxglove (:class:`ship_bridge.foxglove_view.FoxgloveView`).
    """
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    from ship_bridge.status import StatusBoard
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    from ship_msgs.convert import InvalidMessage, parse_joint_state, read_diagnostics, untagged_diagnostics

    board = StatusBoard(p.info.steering_joint)

    def on_state(data):
        try:
            ns, _, joints = parse_joint_state(data, key=key, topic=T.STATE.name)
        except InvalidMessage:
            return  # the plant and the controllers report bad or foreign states; the display shows the last good one
        board.state(ns, joints)

    def on_diagnostics(data):
        own = untagged_diagnostics(data, key)
        if own is not None:
            board.diagnostics(read_diagnostics(deserialize_message(own, DiagnosticArray)))

    def on_set_course(data):
        try:
            board.set_course(math.degrees(parse_joint_state(data, ("course",), key=key, topic=T.SET_COURSE.name)[2]["course"][0]))
        except InvalidMessage:
            pass

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)  # bringup's own handlers stop the graph in order
    try:
        node = Node("bridge_status")
        rosenv.subscribe(node, T.STATE, on_state, raw=True)
        rosenv.subscribe(node, T.SET_COURSE, on_set_course, raw=True)
        rosenv.subscribe(node, T.XTE_M, lambda msg: board.cross_track_error(msg.data))
        rosenv.subscribe(node, T.DIAGNOSTICS, on_diagnostics, raw=True)
        view = None
        if foxglove_port is not None:
            from ship_bridge.foxglove_view import FoxgloveView

            view = FoxgloveView(node, key, foxglove_port)
            print(f"bringup: Foxglove live view on {view.url} (layout: config/foxglove/ship_bridge.json)", flush=True)
        next_line = time.monotonic() + 1.0
        while children[0].alive and not signals.caught and not claim.conflict:
            rclpy.spin_once(node, timeout_sec=0.1)
            watch.check(children, t0)
            if time.monotonic() >= next_line:
                next_line += 1.0
                print(board.line(), flush=True)
        if view is not None:
            view.stop()
    finally:
        rclpy.try_shutdown()


class Claim:
    """This bringup's claim on its ROS domain, made before any node starts and held for the whole run.

    A ROS node named ``ship_bridge_claim_<wall ns>_<pid>_<host>`` in a thread of bringup's own. After
    ``window`` wall seconds of discovery, the oldest live claim on the domain wins
    (:func:`ship_msgs.graph.claims_before`): a graph already running has the oldest, and of two
    bringups started at the same moment exactly one runs, decided before either publishes anything
    on the graph's topics (the nodes start meanwhile and wait at bringup's gate,
    :func:`ship_msgs.rosenv.wait_at_gate`). The window is longer than Fast DDS's participant
    announcement period (3 s): a new participant that missed the first replies finds the others at
    their next announcement (measured: with a 2 s window, 4 of 20 second graphs found the first one
    only after they had started). The thread goes on looking while the graph runs: an older claim found
    late (a host loaded so heavily that discovery took longer than the window) stops this graph
    (:attr:`conflict`). A claim whose process is gone on this host (killed by SIGKILL; its node stays
    in the ROS graph until its lease runs out) is stale and does not count.
    """

    def __init__(self, window: float = 3.5, period: float = 0.5):
        import threading

        from ship_msgs.graph import claim_name

        self.window = window
        self.period = period
        self.name = claim_name(time.time_ns(), os.getpid())
        self.error: Optional[str] = None
        self.conflict: Optional[str] = None
        self._started = threading.Event()
        self._stop = threading.Event()
        self._looked = threading.Event()
        self._thread = threading.Thread(target=self._run, name="domain-claim", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from ship_msgs.graph import claims_before

        context = rclpy.Context()
        try:
            rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
            node = rclpy.create_node(self.name, context=context)
            ex = SingleThreadedExecutor(context=context)
            ex.add_node(node)
            start = time.monotonic()
            next_look = start + self.window
            while not self._stop.is_set():
                ex.spin_once(timeout_sec=0.05)
                if time.monotonic() >= next_look:
                    older = claims_before(self.name, node.get_node_names())
                    if older and self.conflict is None:
                        self.conflict = older[0]
                    self._looked.set()
                    next_look = time.monotonic() + self.period
        except Exception as exc:  # a claim that cannot look must not stop the run; say so
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            self._looked.set()
            rclpy.try_shutdown(context=context)

    def result(self) -> Optional[str]:
        """After the first look: why this domain is taken (one line), or None (this graph may start)."""
        self._looked.wait()
        if self.conflict is None:
            return None
        domain = os.environ.get("ROS_DOMAIN_ID", "0")
        other = (int(domain) + 1) % rosenv.SAFE_DOMAINS.stop if domain.isdigit() else 1
        return (f"ROS_DOMAIN_ID {domain} is taken by another ship-bridge graph (its claim {self.conflict} is older than this "
                f"one's); stop it, or start this one on another domain, e.g. ROS_DOMAIN_ID={other} python scripts/bringup.py ...")

    def release(self) -> None:
        """Give the claim up (bringup is leaving): the thread's ROS context is shut down before the process exits."""
        self._stop.set()
        self._thread.join()


@dataclass(frozen=True)
class Plan:
    """A validated run, before any process starts."""

    spec: Any  # RunSpec
    info: Any  # VesselInfo
    log_dir: Path
    run_file: Path


def graph_identity(mapping: dict, lockstep: bool) -> str:
    """The graph's identity: a lockstep run's is a hash of what it runs (same run, same bytes in the log);
    a live run's is random (two live graphs never share one)."""
    if not lockstep:
        return "g" + secrets.token_hex(4)
    return "g" + hashlib.sha256(json.dumps(mapping, sort_keys=True, default=str).encode()).hexdigest()[:8]


def sea_from_flags(args: argparse.Namespace, default: Optional[str] = None) -> Optional[dict]:
    """The ``waves`` mapping the sea flags ask for; without any, the ``default`` sea's (a live vessel's
    ``live_sea``), else None (leave the scenario's). Kind ``none`` is a calm sea."""
    sea = args.sea
    if sea is None and args.hs is None and args.t0 is None:
        if default is None:
            return None
        sea = default
    if sea == "calm":
        if args.hs is not None or args.t0 is not None:
            raise ConfigError("--sea calm: expected no --hs or --t0 with a calm sea")
        return {"kind": "none"}
    hs, t0 = SEA_STATES[sea or "ss5"]
    return {"kind": "irregular", "significant_height_m": hs if args.hs is None else args.hs,
            "modal_period_s": t0 if args.t0 is None else args.t0, "direction_deg": args.wave_direction}


def plan(args: argparse.Namespace) -> Plan:
    """Everything bringup checks before it starts a process: flags, scenario, vessel, gains and settings, parameters
    files (:mod:`ship_bridge.paramfiles`), log directory. A refused run leaves no run directory behind.

    Raises
    ------
    ConfigError
        With one line naming the file, key, value and what was expected.
    """
    from roll_stabilizer.config import load_stabilizer_config
    from ship_autopilot.pd import load_gains
    from ship_autopilot.supervision import AutopilotConfig
    from ship_base.config import check_setting, load, load_file, resolve
    from ship_bridge.paramfiles import check_files, run_nodes
    from ship_sim.cruise.params import WavesConfig
    from ship_sim.scenario import RunSpec, Scenario, check_parameters_file, complete, scenario_data, write_run
    from ship_sim.vessel import check_context, vessel_info

    settings = (("--rtf", args.rtf, RunSpec, "rtf"), ("--seed", args.seed, Scenario, "seed"), ("--speed-kn", args.speed_kn, Scenario, "speed_kn"),
                ("--hs", args.hs, WavesConfig, "significant_height_m"), ("--t0", args.t0, WavesConfig, "modal_period_s"),
                ("--wave-direction", args.wave_direction, WavesConfig, "direction_deg"))
    for flag, value, cls, key in settings:
        if value is not None:
            check_setting(cls, key, value, flag)  # by the setting it goes into, the message naming the flag
    for flag, value, folder in (("--scenario", args.scenario, "scenarios"), ("--vessel", None if args.scenario else args.vessel, "vessels"),
                                ("--gains", args.gains, "gains"), ("--sensors", args.sensors, "sensors")):
        if value is not None:
            try:
                resolve(value, folder)
            except ConfigError as exc:
                raise ConfigError(f"{flag} {value}: {exc}") from None
    for path in args.params or ():
        try:
            check_parameters_file(path)
        except ConfigError as exc:
            raise ConfigError(f"--params {exc}") from None
    if args.summary_json and not args.summary_json.parent.is_dir():
        raise ConfigError(f"--summary-json {args.summary_json}: no such directory {args.summary_json.parent}")
    lockstep = bool(args.scenario) and not args.live
    if args.foxglove:
        if lockstep:
            raise ConfigError("--foxglove: the live view is for live runs (add --live, or leave out --scenario)")
        if not 0 <= args.foxglove_port <= 65535:
            raise ConfigError(f"--foxglove-port: expected a TCP port 0..65535, found {args.foxglove_port}")
        import importlib.util

        if importlib.util.find_spec("foxglove") is None:
            raise ConfigError("--foxglove: the Foxglove SDK is not installed (pip install -e '.[foxglove]')")
    if args.scenario:
        mapping, where = scenario_data(args.scenario, seed=args.seed)
    else:
        where = "--vessel:"
        mapping = complete({"vessel": args.vessel, "name": f"live_{args.vessel}", "seed": args.seed or 0}, where)
        mapping["sensors"] = vessel_info(args.vessel).bridge.sensors  # the vessel's instruments (a scenario names its own)
    if args.gains:
        mapping["gains"] = args.gains
    if args.sensors:
        mapping["sensors"] = args.sensors
    if args.speed_kn is not None:
        mapping["speed_kn"] = args.speed_kn
    sea = sea_from_flags(args, None if args.scenario else vessel_info(args.vessel).bridge.live_sea)
    if sea is not None:
        mapping["waves"] = sea
        if sea["kind"] == "none":
            mapping.pop("waves")
    if args.params:
        mapping["parameters"] = [*mapping.get("parameters", ()), *(str(path.resolve()) for path in args.params)]
    scenario = load(Scenario, mapping, where)
    info = vessel_info(scenario.vessel, scenario.speed_kn)
    check_context(info, scenario.vessel_context(), where)
    load_gains(mapping["gains"])
    load_file(AutopilotConfig, resolve(mapping["autopilot"], "autopilot"))
    if T.STABILIZER in mapping["controllers"]:
        load_stabilizer_config(mapping["stabilizer"])
    check_files(scenario.parameters, run_nodes(scenario, mapping, info))
    graph_id = graph_identity(mapping, lockstep)
    load(RunSpec, {"graph_id": graph_id, "lockstep": lockstep, "rtf": args.rtf, "scenario": mapping}, where)  # in the scenario's words
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    name = f"{mapping.get('name', 'run')}_{stamp}"
    log_dir = args.log_dir / name
    n = 1
    while log_dir.exists():
        n += 1
        log_dir = args.log_dir / f"{name}-{n}"
    try:
        (log_dir / "nodes").mkdir(parents=True)
    except OSError as exc:
        raise ConfigError(f"--log-dir {args.log_dir}: cannot create the run directory there ({exc.strerror})") from None
    run_file = log_dir / "run.yaml"
    try:
        spec = write_run(run_file, mapping, graph_id, lockstep, args.rtf)
    except (ConfigError, OSError) as exc:

        shutil.rmtree(log_dir, ignore_errors=True)  # a refused run leaves no directory behind
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(f"--log-dir {args.log_dir}: cannot write the run file there ({exc})") from None
    return Plan(spec, info, log_dir, run_file)


def node_args(p: Plan, role: str) -> list[str]:
    """The command line every node gets: the run file and where to write its stats."""
    return ["--run", str(p.run_file), "--stats", str(p.log_dir / "nodes" / f"{role}.json")]


def ros_args(p: Plan) -> list[str]:
    """The ROS arguments every node gets: the run's parameters files (each node takes its own entries)."""
    return [arg for path in p.spec.scenario.parameters for arg in ("--params-file", path)]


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
    cleaned = rosenv.clean_stale_shm()  # shared memory left by processes killed earlier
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
    env = {**env, **LinkKey.generate().env(), rosenv.GATE_ENV: str(gate)}
    key = LinkKey.from_env(env)
    scenario = p.spec.scenario
    children: list[Child] = []
    watch = Watch(env, p.log_dir, restart=args.restart)
    wall0 = time.monotonic()
    failed_start: Optional[Child] = None
    try:
        if not signals.caught:
            recorder = start(T.RECORDER, T.NODES[T.RECORDER], [*node_args(p, T.RECORDER), "--out", str(p.log_dir), "--file-index=0"], env)
            ctrl = [start(role, T.CONTROLLERS[role].module, node_args(p, role), env, ros_args(p)) for role in scenario.controllers]
            ctrl += [start(T.SENSORS, T.NODES[T.SENSORS], node_args(p, T.SENSORS), env, ros_args(p))] if scenario.measured else []
            plant = start(T.PLANT, T.NODES[T.PLANT], node_args(p, T.PLANT), env, ros_args(p))
            children = [plant, *ctrl, recorder]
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
            _status_loop(p, key, children, watch, wall0, signals, claim, args.foxglove_port if args.foxglove else None)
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
    summary = _finite_or_none(summary)
    text = json.dumps(summary, indent=2)
    (p.log_dir / "summary.json").write_text(text)
    if args.summary_json:
        args.summary_json.write_text(text)
    ran = bool(summary["plant"] and summary["plant"]["steps"] > 0)
    return 0 if ran and not watch.events else 1  # a node that died makes the run fail, even if the plant carried on


if __name__ == "__main__":
    sys.exit(main())
