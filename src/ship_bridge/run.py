"""Run the real graph from Python: one call for a scenario, a handle for a live graph.

Tests, benchmarks and the reproductions run the graph the way a user does (``bringup`` with every
node its own process) through these two, instead of writing the command line out each time::

    result = run_scenario("course_change_30", log_dir=tmp)       # lockstep to the end
    result.summary["course_changes"][0]["rise_time_s"]

    with LiveGraph(log_dir=tmp, vessel="cruise_ship", rtf=10) as graph:   # until stopped
        ...                                                               # drive it from outside
    graph.result.summary
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence

import yaml

BRINGUP = [sys.executable, "-m", "ship_bridge.bringup"]


@dataclass(frozen=True)
class RunResult:
    """What a bringup run left: its exit code, its summary (None if it wrote none) and its output."""

    returncode: int
    summary: Optional[dict[str, Any]]
    stdout: str
    stderr: str

    @property
    def log(self) -> Path:
        if not self.summary:
            raise RuntimeError(f"the run wrote no summary (exit code {self.returncode}):\n{self.stdout}\n{self.stderr}")
        return Path(self.summary["log"])

    def check(self) -> "RunResult":
        """This result, or RuntimeError with the run's output if it failed."""
        if self.returncode != 0 or not self.summary:
            raise RuntimeError(f"bringup failed (exit code {self.returncode}):\n{self.stdout[-3000:]}\n{self.stderr[-3000:]}")
        return self


def _environment(domain_id: Optional[int], env: Optional[Mapping[str, str]]) -> dict[str, str]:
    out = dict(os.environ if env is None else env)
    if domain_id is not None:
        out["ROS_DOMAIN_ID"] = str(domain_id)
    return out


def _scenario_arg(scenario: str | Path | Mapping[str, Any], log_dir: Path) -> str:
    """A scenario name or path as given; a mapping written to a YAML file beside the logs."""
    if isinstance(scenario, Mapping):
        log_dir.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f"{scenario.get('name', 'scenario')}-", suffix=".yaml", dir=log_dir)
        with os.fdopen(fd, "w") as f:
            yaml.safe_dump(dict(scenario), f, sort_keys=False)
        return name
    return str(scenario)


def _args(log_dir: Path, summary: Path, scenario=None, seed=None, live=False, rtf=None, vessel=None, gains=None, restart=False,
          extra: Sequence[str] = ()) -> list[str]:
    args = ["--log-dir", str(log_dir), "--summary-json", str(summary)]
    if scenario is not None:
        args += ["--scenario", _scenario_arg(scenario, log_dir)]
    if seed is not None:
        args += ["--seed", str(seed)]
    if live:
        args.append("--live")
    if rtf is not None:
        args += ["--rtf", str(rtf)]
    if vessel is not None:
        args += ["--vessel", vessel]
    if gains is not None:
        args += ["--gains", str(gains)]
    if restart:
        args.append("--restart")
    return args + list(extra)


def _summary(path: Path) -> Optional[dict[str, Any]]:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def run_scenario(scenario: str | Path | Mapping[str, Any], *, log_dir: str | Path, seed: Optional[int] = None, live: bool = False,
                 rtf: Optional[float] = None, gains: Optional[str] = None, restart: bool = False, extra: Sequence[str] = (),
                 domain_id: Optional[int] = None, env: Optional[Mapping[str, str]] = None, timeout: Optional[float] = 900.0) -> RunResult:
    """Run a scenario through bringup to its end and return its result (``.check()`` raises on failure).

    Parameters
    ----------
    scenario : str, Path or mapping
        A name in ``config/scenarios``, a file, or the scenario itself as a mapping (YAML keys).
    log_dir : path
        Where the run directory goes.
    seed, live, rtf, gains, restart
        bringup's flags.
    extra : sequence of str
        More bringup flags.
    domain_id : int, optional
        ROS domain of the graph (default: the environment's).
    env : mapping, optional
        Environment (default: this process's).
    timeout : float, optional
        Wall seconds before the run is killed (``subprocess.TimeoutExpired``).
    """
    log_dir = Path(log_dir)
    log_dir.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix="summary-", suffix=".json", dir=log_dir)
    os.close(fd)
    summary = Path(name)
    args = _args(log_dir, summary, scenario, seed, live, rtf, None, gains, restart, extra)
    proc = subprocess.run([*BRINGUP, *args], capture_output=True, text=True, env=_environment(domain_id, env), timeout=timeout)
    result = RunResult(proc.returncode, _summary(summary), proc.stdout, proc.stderr)
    summary.unlink(missing_ok=True)
    return result


def children_of(bringup_pid: int) -> dict[str, int]:
    """Pids of a bringup's node processes by role (from their command lines)."""
    from ship_bridge.supervisor import NODE_MODULES

    modules = {m.__name__: r for r, m in NODE_MODULES.items()}
    out = {}
    listing = subprocess.run(["ps", "-o", "pid=,args=", "--ppid", str(bringup_pid)], capture_output=True, text=True).stdout
    for line in listing.splitlines():
        pid, args = line.strip().split(None, 1)
        for module, role in modules.items():
            if f"-m {module} " in f"{args} ":
                out[role] = int(pid)
    return out


class LiveGraph:
    """A graph started with bringup that runs until :meth:`stop` (SIGINT, as Ctrl-C) or its scenario's end.

    Use as a context manager; the run's result is in :attr:`result` after the ``with`` block.

    Parameters
    ----------
    log_dir : path
    scenario, vessel, seed, rtf, restart, gains, extra
        bringup's flags (``--live`` is implied).
    domain_id, env
        As :func:`run_scenario`.
    """

    def __init__(self, *, log_dir: str | Path, scenario: str | Path | Mapping[str, Any] | None = None, vessel: Optional[str] = None,
                 seed: Optional[int] = None, rtf: Optional[float] = None, restart: bool = False, gains: Optional[str] = None,
                 extra: Sequence[str] = (), domain_id: Optional[int] = None, env: Optional[Mapping[str, str]] = None):
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix="summary-", suffix=".json", dir=self.log_dir)
        os.close(fd)
        self._summary = Path(name)
        self._args = _args(self.log_dir, self._summary, scenario, seed, True, rtf, vessel, gains, restart, extra)
        self._env = _environment(domain_id, env)
        self.proc: Optional[subprocess.Popen] = None
        self.result: Optional[RunResult] = None

    def start(self) -> "LiveGraph":
        self.proc = subprocess.Popen([*BRINGUP, *self._args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=self._env)
        return self

    @property
    def pid(self) -> int:
        assert self.proc is not None
        return self.proc.pid

    def children(self) -> dict[str, int]:
        """Pids of the graph's node processes by role."""
        return children_of(self.pid)

    def wait(self, timeout: Optional[float] = None) -> RunResult:
        """Wait for the graph to end by itself (a live scenario's end)."""
        assert self.proc is not None
        out, err = self.proc.communicate(timeout=timeout)
        self.result = RunResult(self.proc.returncode, _summary(self._summary), out, err)
        self._summary.unlink(missing_ok=True)
        return self.result

    def stop(self, timeout: float = 60.0) -> RunResult:
        """Ctrl-C the graph and wait for its summary."""
        assert self.proc is not None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            return self.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.wait(10.0)

    def __enter__(self) -> "LiveGraph":
        return self.start()

    def __exit__(self, *exc) -> None:
        if self.result is None:
            self.stop()
