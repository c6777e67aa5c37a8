"""Two engines for one case, one set of physics: the ROS-free closed loop (fast) and the node graph (fidelity).

Both start from the same scenario mapping (:func:`scenario_mapping`: the template with the case's
speed, sea, heading, seed, gains and design) and give the same :class:`Series` of ``/ship/state``:

- :data:`Engine.FAST` runs, in this process, the objects the nodes run: the plant's vessel
  (``load_vessel``, its ``step`` and ``joint_state``), the autopilot's core
  (:func:`ship_autopilot.setup.load_autopilot`) and the stabilizer's core
  (:func:`roll_stabilizer.stabilizer.build_core`, designed on the same vessel without its sea), in the
  lockstep order of :mod:`ship_sim.lockstep`: the state of step k (heading compass-wrapped, as the
  plant publishes it) goes to every controller, their contributions to one actuator add up, the
  plant integrates one period. The vectorised part is inside the plant (its period map); the
  loop itself is scalar because the controllers close it every period.
- :data:`Engine.GRAPH` runs the scenario through bringup (:func:`ship_bridge.run.run_scenario`),
  every node its own process, on the ROS domain and log directory it is given, and reads
  ``/ship/state`` back from the MCAP log.

:func:`metrics` reduces a series to the case's row: roll RMS and peak, heading error RMS and
peak against the course in force (course keeping), fin and pod RMS, over the case's window.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np
import yaml

from ship_bridge.campaign.grid import Case, Engine

#: Joints a series keeps from ``/ship/state`` (the cruise ship's; positions [rad]).
JOINTS = ("roll", "yaw", "fin", "pod")


@dataclass(frozen=True)
class Series:
    """``/ship/state`` of one run: sim time [s] and joint positions [rad], heading unwrapped."""

    t: np.ndarray
    roll: np.ndarray
    heading: np.ndarray
    fin: np.ndarray
    pod: np.ndarray


def _series(t: np.ndarray, rows: np.ndarray) -> Series:
    """A series of ``rows`` (columns :data:`JOINTS`, heading compass-wrapped as published)."""
    return Series(t=t, roll=rows[:, 0], heading=np.unwrap(rows[:, 1]), fin=rows[:, 2], pod=rows[:, 3])


def scenario_mapping(case: Case, workdir: Path) -> dict[str, Any]:
    """The scenario of ``case`` as YAML keys: its template with the case's inputs.

    The course schedule, initial heading and controller settings are the template's. A case with a
    stabilizer gets its design (file and overrides) written to ``workdir`` and the stabilizer among
    its controllers; without one the autopilot steers alone.
    """
    from ship_msgs import topics as T
    from ship_sim.scenario import scenario_data

    data, _ = scenario_data(case.scenario, case.seed)
    waves = dict(data.get("waves") or {})
    waves.update(kind="irregular", significant_height_m=case.significant_height, modal_period_s=case.modal_period,
                 direction_deg=math.degrees(case.heading))
    data.update(name=f"case-{case.hash}", speed_kn=case.speed_kn, duration_s=case.duration, gains=case.gains, waves=waves,
                controllers=[T.AUTOPILOT] + ([T.STABILIZER] if case.stabilizer is not None else []))
    if case.stabilizer is not None:
        workdir.mkdir(parents=True, exist_ok=True)
        path = workdir / f"stabilizer-{case.hash}.yaml"
        path.write_text(yaml.safe_dump(case.stabilizer, sort_keys=False))
        data["stabilizer"] = str(path)
    return data


def run_fast(case: Case, workdir: Path, domain_id: Optional[int] = None) -> Series:
    """The case's closed loop without ROS (module docstring); ``domain_id`` is unused."""
    from roll_stabilizer.config import load_stabilizer_config
    from roll_stabilizer.stabilizer import build_core
    from ship_autopilot.setup import load_autopilot
    from ship_base.config import load
    from ship_base.units import NS
    from ship_bridge.lockstep_loop import lockstep
    from ship_msgs import topics as T
    from ship_sim.scenario import Scenario, complete
    from ship_sim.vessel import load_vessel, vessel_info

    sc = load(Scenario, complete(scenario_mapping(case, workdir), "case:"), "case:")
    info = vessel_info(sc.vessel, sc.speed_kn)
    vessel = load_vessel(info, sc.vessel_context())
    autopilot, problem = load_autopilot(sc.gains, sc.autopilot, info.steering_limit, info.sample_period)
    if problem:
        raise ValueError(f"autopilot gains {sc.gains!r}: {problem}")
    stabilizer = None
    if T.STABILIZER in sc.controllers:
        stabilizer, _ = build_core(load_stabilizer_config(sc.stabilizer), load_vessel(vessel_info(sc.vessel, sc.speed_kn)),
                                   hold_heading=T.AUTOPILOT not in sc.controllers)
    states = list(lockstep(sc, vessel, info, autopilot, stabilizer))
    cols = [vessel.joint_names.index(j) for j in JOINTS]
    rows = np.array([[s.position[c] for c in cols] for s in states])
    t = np.array([s.t_ns for s in states], dtype=np.int64)
    return _series(t / NS, rows)  # int64 ns / 1e9: the graph's stamps, to the bit


def run_graph(case: Case, workdir: Path, domain_id: Optional[int] = None) -> Series:
    """The case through bringup on ROS domain ``domain_id``, its log in ``workdir`` (removed after reading)."""
    from ship_base.units import NS
    from ship_bridge.bag import read_messages
    from ship_bridge.run import run_scenario
    from ship_msgs import topics as T
    from ship_msgs.convert import read_joint_state
    from ship_sim.vessel import vessel_info

    logs = workdir / f"logs-{case.hash}"
    try:
        result = run_scenario(scenario_mapping(case, workdir), log_dir=logs, domain_id=domain_id).check()
        states = [read_joint_state(m) for _, _, m in read_messages(result.log, [T.STATE.name])]
    finally:
        shutil.rmtree(logs, ignore_errors=True)
    stamps = np.array([ns for ns, _ in states], dtype=np.int64)
    period_ns = int(round(vessel_info(case_vessel(case), case.speed_kn).sample_period * NS))
    expected = np.arange(int(round(case.duration * NS / period_ns)) + 1, dtype=np.int64) * period_ns
    if stamps.shape != expected.shape or np.any(stamps != expected):
        # a log that lost states would give metrics of another series: fail the case (it is retried once)
        raise RuntimeError(f"graph log {result.log} holds {stamps.size} states, expected {expected.size} at every "
                           f"{period_ns / NS:g} s to {case.duration:g} s")
    rows = np.array([[j[name][0] for name in JOINTS] for _, j in states])
    return _series(stamps / NS, rows)  # as the fast engine's times, to the bit


def case_vessel(case: Case) -> str:
    """The vessel of the case's scenario template."""
    from ship_sim.scenario import scenario_data

    return scenario_data(case.scenario)[0]["vessel"]


#: Engine -> ``run(case, workdir, domain_id) -> Series``.
ENGINES: dict[Engine, Callable[[Case, Path, Optional[int]], Series]] = {Engine.FAST: run_fast, Engine.GRAPH: run_graph}


def course_in_force(case: Case, t: np.ndarray) -> np.ndarray:
    """The course ordered at each of ``t`` [s] by the template's schedule (initial heading before the first) [rad]."""
    from ship_sim.scenario import load_scenario

    sc = load_scenario(case.scenario, case.seed)
    course = np.full(t.size, sc.initial_heading)
    for e in sc.setpoints:
        course[t >= e.time - 1e-9] = e.course
    return course


def metrics(case: Case, s: Series) -> dict[str, float]:
    """The case's row: roll, course keeping and actuator use over ``[window_start, duration]`` [deg].

    Roll RMS and peak; heading error (heading minus the course in force, wrapped to +-180 deg) RMS
    and peak; fin and pod angle RMS; and the samples the window holds.
    """
    sel = s.t >= case.window_start - 1e-9
    err = (s.heading - course_in_force(case, s.t) + math.pi) % (2 * math.pi) - math.pi

    def rms(x: np.ndarray) -> float:
        return math.degrees(float(np.sqrt(np.mean(x[sel] ** 2))))

    def peak(x: np.ndarray) -> float:
        return math.degrees(float(np.max(np.abs(x[sel]))))

    return dict(roll_rms_deg=rms(s.roll), roll_max_deg=peak(s.roll), heading_error_rms_deg=rms(err), heading_error_max_deg=peak(err),
                fin_rms_deg=rms(s.fin), pod_rms_deg=rms(s.pod), samples=int(np.count_nonzero(sel)))
