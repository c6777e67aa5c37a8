"""Bringup's run planning: every flag, file and setting checked, the run file written, before any process starts.

A refused run is one :class:`~ship_base.config.ConfigError` line naming the flag or the file, the key, the value and
what was expected, and leaves no run directory behind.
"""

from __future__ import annotations

import argparse
import datetime as dt
import hashlib
import json
import secrets
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

from ship_base.config import ConfigError
from ship_msgs import topics as T
from ship_sim.vessel import SEA_STATES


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
    if args.nmea:
        from ship_bridge.nmea_io import NmeaSockets

        try:
            NmeaSockets(args.nmea).close()  # a port in use is refused now, before the graph starts
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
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
