"""The autotune's off-line work, ROS-free: its settings, the disturbance a record shows, identification and the RCGA.

What :class:`ship_autopilot.autotune.Autotune` hands its worker once the zigzag is sailed
(:func:`identify_and_tune`): Nomoto's model fitted to the record
(:func:`ship_autopilot.identify.identify_nomoto`), made the ore carrier's model with the vessel's
known particulars (:func:`tuning_params`), the yaw-rate disturbance measured from the fit's residual
(:func:`measured_disturbance`), and paper 1's RCGA on it (:func:`ship_autopilot.tuning.tune`, eqs. 5-9).
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING

import numpy as np

from ship_autopilot.pd import PDGains
from ship_autopilot.zigzag import ZigzagSpec
from ship_base.config import ConfigError, setting
from ship_base.units import DEG

if TYPE_CHECKING:  # the identification (scipy's optimisers, a second to import) is imported where it runs
    from ship_autopilot.identify import ManoeuvreRecord, Nomoto, NomotoFit


class Phase(str, Enum):
    """Where an autotune is (the value is what ``ros2 param get /autopilot autotune.phase`` shows)."""

    IDLE = "idle"
    STEADYING = "steadying"
    ZIGZAG = "zigzag"
    IDENTIFYING = "identifying"
    TUNING = "tuning"
    SWITCHING = "switching"
    DONE = "done"
    REFUSED = "refused"
    ABORTED = "aborted"


@dataclass(frozen=True)
class AutotuneSettings:
    """How an autotune sails, identifies, tunes and switches (SI inside; YAML keys in degrees and seconds).

    Attributes
    ----------
    zigzag_rudder, zigzag_heading : float
        ``a`` and ``b`` of the zigzag [rad] (10/10 by default, the standard's).
    reversals : int
        Rudder reversals (3 are the fewest the identification takes; 9 hold K and T within 15 % in
        paper 1's disturbance).
    settle : float
        The record goes on for this fraction of a mean half-period after the last reversal.
    steady_error, steady_rate : float
        The zigzag starts once the heading error [rad] and the yaw rate [rad/s] are within these.
    course_changes : tuple of float
        Course changes the RCGA tunes for [rad] (paper 1's 30 deg).
    time_margin : float
        Taken off the rise and settling limits [s]: the identified model is not the ship.
    population, generations, seed : int
        The RCGA's (paper 1's 50, 100 generations; the seed of its generator).
    disturbance_floor : float
        Measured yaw-rate disturbance std [rad/s] below which the tuning model is calm.
    blend_time : float
        Shortest blend from the old to the new gains [s].
    bump_tolerance : float
        Largest move of the rudder order [rad] the switch may add at one state.
    """

    zigzag_rudder: float = setting("zigzag_rudder_deg", scale=DEG, lo=1.0, hi=35.0, expect="a zigzag rudder angle in deg", default=10.0 * DEG)
    zigzag_heading: float = setting("zigzag_heading_deg", scale=DEG, lo=1.0, hi=45.0, expect="a zigzag heading change in deg", default=10.0 * DEG)
    reversals: int = setting("reversals", lo=3, hi=20, expect="a number of rudder reversals", default=4)
    settle: float = setting("settle", lo=0.0, hi=3.0, expect="a fraction of a half-period", default=1.0)
    steady_error: float = setting("steady_error_deg", scale=DEG, lo=0.0, hi=10.0, lo_open=True, expect="a heading error in deg", default=1.0 * DEG)
    steady_rate: float = setting("steady_rate_deg_s", scale=DEG, lo=0.0, hi=1.0, lo_open=True, expect="a yaw rate in deg/s", default=0.02 * DEG)
    course_changes: tuple[float, ...] = setting("course_changes_deg", scale=DEG, lo=-179.0, hi=179.0, expect="course changes in deg",
                                                default=(30.0 * DEG,))
    time_margin: float = setting("time_margin_s", lo=0.0, hi=50.0, hi_open=True, expect="a margin in s", default=0.5)
    population: int = setting("population", lo=4, hi=1000, expect="an RCGA population", default=50)
    generations: int = setting("generations", lo=1, hi=10000, expect="a number of generations", default=100)
    seed: int = setting("seed", lo=0, expect="a seed", default=0)
    disturbance_floor: float = setting("disturbance_floor_deg_s", scale=DEG, lo=0.0, expect="a yaw-rate std in deg/s", default=0.002 * DEG)
    blend_time: float = setting("blend_time_s", lo=0.0, hi=600.0, lo_open=True, expect="a time in s", default=30.0)
    bump_tolerance: float = setting("bump_tolerance_deg", scale=DEG, lo=0.0, hi=5.0, lo_open=True, expect="a rudder angle in deg", default=0.05 * DEG)

    @property
    def zigzag(self) -> ZigzagSpec:
        return ZigzagSpec(self.zigzag_rudder, self.zigzag_heading, reversals=self.reversals)


# ---- the worker's job: identify, then tune (pure functions, no machine state) -------------------------------------

@dataclass(frozen=True)
class Disturbance:
    """A yaw-rate disturbance measured from a fit's residual: first-order Gauss-Markov (paper 1's eq. 3 r_d).

    Attributes
    ----------
    std : float
        Standard deviation [rad/s].
    correlation_time : float
        From the residual's lag-one autocorrelation [s].
    """

    std: float
    correlation_time: float


def measured_disturbance(record: ManoeuvreRecord, model: Nomoto) -> Disturbance:
    """The yaw-rate residual of ``model`` on ``record`` as a disturbance (std and correlation time).

    The residual is the measured rate less the model's forced response and its free response
    (``sum c_i exp(-t / T_i)``, fitted by linear least squares, as the identification fits it).
    """
    from ship_autopilot.identify import poles, simulate_nomoto

    r = np.asarray(record.yaw_rate, float)
    forced, _ = simulate_nomoto(record.dt, record.rudder, model)
    t = np.arange(len(r)) * record.dt
    basis = np.column_stack([np.exp(-t / T) for T in poles(model)])
    c, *_ = np.linalg.lstsq(basis, r - forced, rcond=None)
    e = r - forced - basis @ c
    std = float(np.std(e))
    rho = float(np.dot(e[1:], e[:-1]) / max(np.dot(e, e), 1e-300))
    correlation = -record.dt / math.log(rho) if 0.0 < rho < 1.0 else record.dt
    return Disturbance(std, correlation)


def tuning_params(known, model: Nomoto):
    """The ore carrier's parameters (:class:`ship_sim.ore_carrier.OreCarrierParams`) with ``model``'s K, T1, T2, T3.

    ``known`` gives what a ship knows of itself: length and speed (the time scale L/U of the
    non-dimensional coefficients), steering gear, energy-loss coefficients, control period.

    Raises
    ------
    IdentificationRefused
        ``not_tunable``: the model is not one of eq. 2 with positive time constants and ``T3 >= 0``.
    """
    from ship_autopilot.identify import IdentificationRefused
    from ship_sim.ore_carrier import NomotoCoefficients

    ts = known.time_scale
    try:
        nomoto = NomotoCoefficients(T1=model.T1 / ts, T2=model.T2 / ts, T3=model.T3 / ts, K=model.K * ts)
        for f in dataclasses.fields(nomoto):
            value = getattr(nomoto, f.name)
            if not (value > 0.0 or (f.name == "T3" and value == 0.0)):
                raise ConfigError(f"{f.name}' = {value:.4g}")
        return dataclasses.replace(known, nomoto=nomoto)
    except ConfigError as exc:
        raise IdentificationRefused("not_tunable", f"the identified model is not one the tuner takes (eq. 2 with positive "
                                    f"time constants, T3 >= 0, T2 < T1): {exc}") from None


class Cancelled(Exception):
    """The autotune was aborted while its worker ran."""


@dataclass
class Progress:
    """What the worker has got to, read by the machine between states (plain attributes: one writer, one reader).

    Attributes
    ----------
    phase : Phase
        ``IDENTIFYING`` or ``TUNING``.
    generation : int
        RCGA generations done.
    cancel : threading.Event
        Set by an abort: the worker stops at its next generation.
    """

    phase: Phase = Phase.IDENTIFYING
    generation: int = 0
    cancel: threading.Event = field(default_factory=threading.Event)


@dataclass(frozen=True)
class Tuned:
    """What the worker found.

    Attributes
    ----------
    fit : NomotoFit
    disturbance : Disturbance
        Measured from the residual.
    disturbed : bool
        The tuning model took it (its std above the floor).
    gains : PDGains
    predicted : dict
        Per course change of the tuning [deg]: overshoot [deg], rise and settling time [s] and J
        on the identified model.
    wall : float
        Wall seconds of identification and tuning.
    """

    fit: NomotoFit
    disturbance: Disturbance
    disturbed: bool
    gains: PDGains
    predicted: dict
    wall: float


def identify_and_tune(record: ManoeuvreRecord, known, settings: AutotuneSettings, progress: Progress) -> Tuned:
    """The worker's job: Nomoto identified from ``record``, then the RCGA of paper 1 on it.

    Parameters
    ----------
    record : ManoeuvreRecord
        The zigzag's record.
    known : OreCarrierParams
        The vessel's known parameters (see :func:`tuning_params`).
    settings : AutotuneSettings
    progress : Progress

    Raises
    ------
    IdentificationRefused
        The fit is refused (``too_short``, ``saturated``, ``too_noisy``, ``unstable``), the model is
        ``not_tunable``, or no gains meet the constraints on it (``infeasible``).
    Cancelled
    """
    from ship_autopilot import tuning
    from ship_autopilot.identify import FitLimits, IdentificationRefused, identify_nomoto
    from ship_autopilot.objective import TuningProblem
    from ship_sim.ore_carrier import OreCarrier
    from ship_sim.yaw_disturbance import YawDisturbance

    t0 = time.perf_counter()
    fit = identify_nomoto(record, order=2, limits=FitLimits(rudder_limit=known.steering.angle_limit))
    params = tuning_params(known, fit.model)
    disturbance = measured_disturbance(record, fit.model)
    disturbed = disturbance.std >= settings.disturbance_floor and disturbance.std > 0.0
    realised = YawDisturbance(std=disturbance.std, correlation_time=disturbance.correlation_time).realise(settings.seed) if disturbed else None
    problem = TuningProblem(OreCarrier(params=params, disturbance=realised), tuple(settings.course_changes), time_margin=settings.time_margin)
    if progress.cancel.is_set():
        raise Cancelled()
    progress.phase = Phase.TUNING

    def generation_done(g: int, best: float) -> None:
        progress.generation = g
        if progress.cancel.is_set():
            raise Cancelled()

    result = tuning.tune(problem, np.random.default_rng(settings.seed), "improved", settings.population, settings.generations, generation_done)
    ev = result.evaluation
    if not bool(ev.feasible()[0]):
        raise IdentificationRefused("infeasible", f"no gains found that meet paper 1's constraints on the identified model "
                                    f"(best kp {result.kp:.3g}, kd {result.kd:.3g} s, F {result.F:.4g})")
    predicted = {f"{math.degrees(c):g}": {"overshoot_deg": math.degrees(ev.overshoot[i, 0]), "rise_time_s": float(ev.rise_time[i, 0]),
                                          "settling_time_s": float(ev.settling_time[i, 0]), "J": float(ev.energy_loss[i, 0])}
                 for i, c in enumerate(ev.changes)}
    return Tuned(fit, disturbance, disturbed, PDGains(kp=result.kp, kd=result.kd), predicted, time.perf_counter() - t0)


def yield_to_the_steering(niceness: int = 10) -> None:
    """Lower this worker thread's scheduling priority (Linux: a thread is a task with its own nice value), so that on a
    loaded host the thread that steers is served first; elsewhere, or where it is refused, nothing changes."""
    import os

    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), niceness)
    except (AttributeError, OSError):
        pass


# ---- the state machine -----------------------------------------------------------------------------------------
