"""Bringup's process supervisor: each node its own process, watched, restarted when the run allows it, stopped in order.

A child gets SIGTERM from Linux if bringup itself is killed (``PR_SET_PDEATHSIG``, asked by the child:
:func:`ship_runtime.process.die_with_parent`), so no node outlives it. The node each role runs is a module imported here (:data:`NODE_MODULES`), started as ``python -m`` that module.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Optional, Sequence

import roll_stabilizer.node
import ship_autopilot.node
import ship_sensors.node
import ship_sim.node
from ship_bridge import nmea_gateway, recorder
from ship_msgs import topics as T
from ship_runtime.process import PARENT_ENV

STOP_TIMEOUT = 5.0  # wall s a child gets to exit after SIGINT before SIGKILL

#: The node module of each role of the graph, run as ``python -m module`` (a controller is declared in
#: :data:`ship_msgs.topics.CONTROLLERS`, its node here).
NODE_MODULES: dict[str, ModuleType] = {T.PLANT: ship_sim.node, T.AUTOPILOT: ship_autopilot.node, T.STABILIZER: roll_stabilizer.node,
                                       T.RECORDER: recorder, T.NMEA: nmea_gateway, T.SENSORS: ship_sensors.node}


@dataclass
class Child:
    """A node process started by bringup (with what it takes to start it again)."""

    role: str
    args: tuple[str, ...]
    proc: subprocess.Popen
    ros_args: tuple[str, ...] = ()
    restarts: int = 0
    reported: bool = False

    @property
    def alive(self) -> bool:
        return self.proc.poll() is None


def start(role: str, args: Sequence[str], env: dict[str, str], ros_args: Sequence[str] = ()) -> Child:
    """Start ``python -m <the role's node module> args [--ros-args ros_args]`` in its own session (Ctrl-C reaches bringup
    only)."""
    cmd = [sys.executable, "-m", NODE_MODULES[role].__name__, *args, *(["--ros-args", *ros_args] if ros_args else [])]
    proc = subprocess.Popen(cmd, env={**env, PARENT_ENV: str(os.getpid())}, start_new_session=True)
    return Child(role, tuple(args), proc, tuple(ros_args))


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
        child = start(c.role, args, self.env, c.ros_args)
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
