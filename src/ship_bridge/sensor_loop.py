"""The autopilot at sea, ROS-free: the plant, the instruments, the wave filter and the PD in one loop, and its figures.

Each control period, in the lockstep graph's order: the plant's true state at t_k; the instruments
(the sensors node's :class:`ship_sensors.readout.SensorsCore`) read the heading and the yaw rate, to which a
wave-frequency yaw may be added that only the instruments see (:func:`wave_yaw`, for a hull
model without wave loads); the autopilot's core answers what they give, through its wave filter
(:meth:`ship_autopilot.core.AutopilotCore.measured`) or reading the instruments' last values
directly; the plant integrates one period with the command. :func:`figures` reduces a run to what
the steering gear and the course keeping cost: heading error RMS, steering angle and rate RMS,
the fraction of time the steering gear slews at its rate limit, and reversals per minute.

Without instruments the autopilot reads the truth, as :func:`ship_bridge.lockstep_loop.lockstep` does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ship_autopilot.core import AutopilotCore
from ship_base.units import DEG, NS
from ship_sensors.readout import SensorsCore
from ship_sensors.suite import SensorSuite
from ship_sim.signals import HarmonicSum, random_phase_process

#: A reversal of the steering angle counts once the angle has moved this far back from its last turning point [rad].
REVERSAL_HYSTERESIS = 0.1 * DEG


@dataclass(frozen=True)
class SteeringRecord:
    """One run: per control period, the truth the figures are taken on (SI).

    Attributes
    ----------
    t : ndarray
        Sim time [s].
    heading : ndarray
        True heading [rad], unwrapped.
    course : ndarray
        The course in force (the autopilot's setpoint) [rad].
    steering, steering_rate : ndarray
        The steering actuator's angle [rad] and rate [rad/s] (the rudder; the cruise ship's pods).
    """

    t: np.ndarray
    heading: np.ndarray
    course: np.ndarray
    steering: np.ndarray
    steering_rate: np.ndarray


def wave_yaw(spectrum, std: float, omega_max: float, components: int, seed: int) -> tuple[HarmonicSum, HarmonicSum]:
    """A wave-frequency yaw psi_w(t) [rad] of the spectrum's shape scaled to ``std``, and its rate [rad/s].

    A constant response amplitude operator: the yaw spectrum is the sea's ``spectrum`` times a
    constant, chosen so that psi_w has the standard deviation ``std``.
    """
    process = random_phase_process(spectrum, 0.0, omega_max, components, np.random.default_rng(seed))
    amplitude = process.amplitude * std / math.sqrt(process.variance)
    return (HarmonicSum(amplitude, process.omega, process.phase),
            HarmonicSum(amplitude * process.omega, process.omega, process.phase + 0.5 * math.pi))


def sail(scenario, vessel, info, autopilot: AutopilotCore, instruments: Optional[SensorsCore] = None,
         wave: Optional[tuple[HarmonicSum, HarmonicSum]] = None, t_end: Optional[float] = None) -> SteeringRecord:
    """The run of ``scenario`` with the autopilot alone, through ``instruments`` (None: the truth).

    Parameters
    ----------
    scenario : ship_sim.scenario.Scenario
        Its setpoints, initial heading and duration are used (heading mode).
    vessel : ship_sim.vessel.Vessel
    info : ship_sim.vessel.VesselInfo
    autopilot : AutopilotCore
        With a heading filter it steers on the filter's estimate; without, on the instruments' last values
        (:meth:`~ship_autopilot.core.AutopilotCore.measured`).
    instruments : SensorsCore, optional
        The sensors node's core, fed the state as the plant publishes it (position 0: heading mode needs
        none); the autopilot reads its heading, rate of turn and steering angle, as on the graph.
    wave : (psi_w, psi_w') , optional
        A wave-frequency yaw [rad] and its rate [rad/s] that the instruments see on top of the plant's.
    """
    names = list(vessel.joint_names)
    i_yaw, i_steer = names.index("yaw"), names.index(info.steering_joint)
    steer = info.actuators_of("autopilot")
    dt = vessel.sample_period
    period_ns = int(round(dt * NS))
    n = int(round((scenario.duration if t_end is None else t_end) / dt))
    orders = {int(round(e.time / dt)): e.course for e in scenario.setpoints}
    x = vessel.initial_state(scenario.initial_heading)
    u = (0.0,) * len(vessel.command_names)
    rows = np.empty((n + 1, 5))
    for k in range(n + 1):
        t_ns = k * period_ns
        t = t_ns / NS
        if k in orders:
            autopilot.set_course(orders[k] % (2.0 * math.pi), t_ns)
        position, velocity = vessel.joint_state(t, x, u)
        psi, r, steering = float(position[i_yaw]), float(velocity[i_yaw]), float(position[i_steer])
        if instruments is None:
            reply = autopilot.state(t_ns, psi % (2.0 * math.pi), r)
        else:
            seen_psi, seen_r = psi, r
            if wave is not None:
                seen_psi, seen_r = psi + float(wave[0](t)), r + float(wave[1](t))
            joints = dict(zip(names, zip(position.tolist(), velocity.tolist())))
            joints.update(yaw=(seen_psi % (2.0 * math.pi), seen_r), north=(0.0, 0.0), east=(0.0, 0.0))
            seen = instruments.state(t_ns, joints).channels
            reply = autopilot.measured(t_ns, seen.get("heading"), seen.get("rate_of_turn"), seen[info.steering_joint])
        course = autopilot.setpoint if autopilot.setpoint is not None else psi
        rows[k] = (t, psi, course, steering, float(velocity[i_steer]))
        if k == n:
            break
        command = 0.0 if reply.command is None else reply.command
        u = tuple(command if name in steer else 0.0 for name in vessel.command_names)
        x = vessel.step(t, x, u)
    return SteeringRecord(t=rows[:, 0], heading=np.unwrap(rows[:, 1]), course=rows[:, 2], steering=rows[:, 3], steering_rate=rows[:, 4])


def reversals(angle: np.ndarray, hysteresis: float = REVERSAL_HYSTERESIS) -> int:
    """Reversals of the direction an angle moves in: turning points it has moved ``hysteresis`` back from."""
    count, direction = 0, 0  # direction of the move: +1 up, -1 down, 0 not yet known
    lo = hi = extreme = float(angle[0])
    for a in angle[1:].tolist():
        if direction == 0:
            lo, hi = min(lo, a), max(hi, a)
            if a - lo >= hysteresis or hi - a >= hysteresis:
                direction, extreme = (1 if a - lo >= hysteresis else -1), a
        elif direction * (a - extreme) > 0:
            extreme = a
        elif abs(a - extreme) >= hysteresis:
            count, direction, extreme = count + 1, -direction, a
    return count


def figures(record: SteeringRecord, window_start: float, rate_limit: Optional[float] = None) -> dict[str, float]:
    """A run's figures over ``[window_start, end]`` (degrees and minutes, the human edge).

    ``heading_error_rms_deg``: true heading minus the course in force; ``steering_rms_deg`` and
    ``steering_rate_rms_deg_s``: the actuator's angle and rate; ``rate_limit_fraction``: the time the
    actuator slews at ``rate_limit`` [rad/s] (None: not given); ``reversals_per_min``.
    """
    sel = record.t >= window_start - 1e-9
    error = (record.heading - record.course + math.pi) % (2.0 * math.pi) - math.pi
    rms = lambda v: math.degrees(float(np.sqrt(np.mean(v[sel] ** 2))))  # noqa: E731
    minutes = (record.t[sel][-1] - record.t[sel][0]) / 60.0
    out = dict(heading_error_rms_deg=rms(error), steering_rms_deg=rms(record.steering), steering_rate_rms_deg_s=rms(record.steering_rate),
               reversals_per_min=float(reversals(record.steering[sel]) / minutes))
    if rate_limit is not None:
        out["rate_limit_fraction"] = float(np.mean(np.abs(record.steering_rate[sel]) >= rate_limit * (1.0 - 1e-9)))
    return out


@dataclass(frozen=True)
class Case:
    """One configuration of the autopilot at sea, run for a seed by :func:`run_case`.

    Attributes
    ----------
    scenario : dict
        A scenario mapping (as a scenario file's keys; ``seed`` is the run's).
    suite : SensorSuite or None
        The instruments the autopilot reads (seeded with the run's seed); None: the truth.
    filtered : bool
        Steer through the autopilot settings' wave filter.
    wave_sea : (float, float) or None
        Significant height [m] and modal period [s] of a sea whose wave-frequency yaw only the
        instruments see (a hull model without wave loads), with the standard deviation
        ``wave_std`` [rad]; beam seas, so the filter's peak is the modal frequency.
    window_start : float
        Start of the figures' window [s].
    """

    scenario: dict
    suite: Optional[SensorSuite] = None
    filtered: bool = False
    wave_sea: Optional[tuple[float, float]] = None
    wave_std: float = 0.0
    window_start: float = 100.0


def run_case(case: Case, seed: int) -> dict[str, float]:
    """The figures (:func:`figures`) of ``case`` with ``seed`` for the scenario's processes, the instruments and the wave yaw."""
    record, rate_limit = case_record(case, seed)
    return figures(record, case.window_start, rate_limit)


def case_record(case: Case, seed: int) -> tuple[SteeringRecord, Optional[float]]:
    """The run of ``case`` with ``seed`` (:func:`run_case`), and its steering gear's rate limit [rad/s] (None: none modelled)."""
    sc, vessel, info, autopilot, instruments, wave = case_loop(case, seed)
    rate_limit = getattr(getattr(info.params, "steering", None), "rate_limit", None)  # the ore carrier's steering gear
    return sail(sc, vessel, info, autopilot, instruments, wave), rate_limit


def case_loop(case: Case, seed: int) -> tuple:
    """What :func:`sail` takes for ``case`` with ``seed``: ``(scenario, vessel, info, autopilot, instruments, wave)``."""
    from ship_autopilot.heading_filter import build_filter, sea_peak_frequency
    from ship_autopilot.pd import load_gains
    from ship_autopilot.supervision import AutopilotConfig
    from ship_base.config import load, load_file, resolve
    from ship_sim.cruise.waves import ittc_spectrum
    from ship_sim.scenario import Scenario, complete
    from ship_sim.vessel import load_vessel, vessel_info

    sc = load(Scenario, complete({**case.scenario, "seed": seed}, "case:"), "case:")
    info = vessel_info(sc.vessel, sc.speed_kn)
    vessel = load_vessel(info, sc.vessel_context())
    config = load_file(AutopilotConfig, resolve(sc.autopilot, "autopilot"))
    wave, peak = None, sea_peak_frequency(sc.waves, info.speed)
    if case.wave_sea is not None:
        hs, t0 = case.wave_sea
        wave = wave_yaw(ittc_spectrum(hs, t0), case.wave_std, 5.0, 400, seed)
        peak = 2.0 * math.pi / t0
    heading_filter = build_filter(config.wave_filter, case.suite, info.sample_period, peak) if case.filtered else None
    autopilot = AutopilotCore(load_gains(sc.gains), info.steering_limit, config, info.sample_period, heading_filter=heading_filter)
    instruments = None if case.suite is None else SensorsCore(case.suite, info.sample_period, seed, info.speed, info.command_names)
    return sc, vessel, info, autopilot, instruments, wave
