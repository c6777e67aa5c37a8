"""Autotune at sea, ROS-free: a zigzag about the course in force, Nomoto identified, the RCGA on the model, a bumpless switch.

:class:`Autotune` is a state machine fed with the autopilot's events, the way
:class:`ship_autopilot.core.AutopilotCore` is: :meth:`~Autotune.start` (sim time, the course in
force, the gains in force), :meth:`~Autotune.state` for each gyro state (heading, yaw rate, rudder
angle) answered with the rudder order, and :meth:`~Autotune.abort`. Its phases (:class:`Phase`):

1. **steadying**: the old gains steer the course in force until the ship is steady on it
   (heading error and rate below :attr:`AutotuneSettings.steady_error` and ``steady_rate``), so the
   record starts from a straight course.
2. **zigzag**: the ``a/b`` zigzag law (:class:`ship_autopilot.zigzag.Zigzag`) about the course in
   force gives the rudder order; heading, rate and rudder angle are recorded. It ends, as
   :func:`ship_autopilot.zigzag.sail_zigzag` does, once the last reversal is ``settle`` of a mean
   half-period behind.
3. **identifying**, **tuning**: in a worker (an ``Executor``; a thread in the node), Nomoto's
   second-order model is fitted to the record (:func:`ship_autopilot.identify.identify_nomoto`), made
   the ore carrier's model with the vessel's known length, speed, steering gear and energy-loss
   coefficients (:func:`tuning_params`), with the yaw-rate disturbance measured from the fit's
   residual where it is above :attr:`AutotuneSettings.disturbance_floor`
   (:func:`measured_disturbance`), and paper 1's RCGA tunes the PD gains on it
   (:func:`ship_autopilot.tuning.tune`, eqs. 5-9). Meanwhile the old gains steer the course in force.
   A refused fit, a model the tuner cannot take, or gains that meet the constraints on no change of
   the model end the autotune **refused**: the old gains stay.
4. **switching**: the gains are blended from the old to the new ones, ``g(s) = g_old + s (g_new -
   g_old)``, ``s`` from 0 to 1 in at least :attr:`AutotuneSettings.blend_time`. **No bump** means:
   at no state does the switch move the rudder order by more than
   :attr:`AutotuneSettings.bump_tolerance` (0.05 deg, a twentieth of the steering gear's 1 deg
   backlash, which it does not even pass on) beyond what the gains of the previous state order from
   the same heading and rate. ``s`` advances by ``min(dt / blend_time, tolerance / |d_new - d_old|)``,
   so the bound holds by construction; the largest jump is measured (:attr:`AutotuneResult.bump`).
5. **done** (new gains in force), **refused** or **aborted** (old gains in force).

An abort (or a course order during the steadying or the zigzag, which are about the old course)
puts the old gains back at once. Everything the bridge shows is in :attr:`Autotune.status`.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Callable, Optional

import numpy as np

from ship_autopilot.pd import PDGains
from ship_autopilot.zigzag import Zigzag, ZigzagSpec
from ship_base.config import ConfigError, setting
from ship_base.units import DEG, wrap_to_pi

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


#: Phases in which the autotune decides the rudder order.
ACTIVE = (Phase.STEADYING, Phase.ZIGZAG, Phase.IDENTIFYING, Phase.TUNING, Phase.SWITCHING)
#: Phases about the course in force when the autotune was ordered (a new course order aborts them).
ON_OLD_COURSE = (Phase.STEADYING, Phase.ZIGZAG)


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
    from ship_sim.ore_carrier import OreCarrier, YawDisturbance

    t0 = time.perf_counter()
    fit = identify_nomoto(record, order=2, limits=FitLimits(rudder_limit=known.steering.angle_limit))
    params = tuning_params(known, fit.model)
    disturbance = measured_disturbance(record, fit.model)
    disturbed = disturbance.std >= settings.disturbance_floor and disturbance.std > 0.0
    realised = YawDisturbance(std=disturbance.std, correlation_time=disturbance.correlation_time).realise(settings.seed) if disturbed else None
    problem = tuning.TuningProblem(OreCarrier(params=params, disturbance=realised), tuple(settings.course_changes), time_margin=settings.time_margin)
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


def _yield_to_the_steering(niceness: int = 10) -> None:
    """Lower this worker thread's scheduling priority (Linux: a thread is a task with its own nice value), so that on a
    loaded host the thread that steers is served first; elsewhere, or where it is refused, nothing changes."""
    import os

    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), niceness)
    except (AttributeError, OSError):
        pass


# ---- the state machine -----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class AutotuneResult:
    """How an autotune ended.

    Attributes
    ----------
    phase : Phase
        ``DONE``, ``REFUSED`` or ``ABORTED``.
    reason : str
        Refused: the refusal's reason (``too_short``, ``saturated``, ``too_noisy``, ``unstable``,
        ``not_tunable``, ``infeasible``, ``incomplete``: states missing from the record, ``failed``);
        aborted: why; done: empty.
    message : str
        For a human.
    old_gains : PDGains
        In force when the autotune was ordered (and after it, unless done).
    tuned : Tuned, optional
        What the worker found (done).
    bump : float
        Largest move of the rudder order the switch added at one state [rad] (done).
    t_start, t_done : float
        Sim times it was ordered and ended [s].
    """

    phase: Phase
    reason: str
    message: str
    old_gains: PDGains
    tuned: Optional[Tuned] = None
    bump: float = 0.0
    t_start: float = math.nan
    t_done: float = math.nan

    @property
    def gains(self) -> PDGains:
        """The gains in force after the autotune."""
        return self.tuned.gains if self.phase is Phase.DONE and self.tuned is not None else self.old_gains

    def headline(self) -> str:
        """A few words: what the status line and ``/diagnostics`` show."""
        if self.phase is Phase.DONE and self.tuned is not None:
            return f"done: kp {self.tuned.gains.kp:.4g}, kd {self.tuned.gains.kd:.4g} s"
        return f"{self.phase.value} ({self.reason}): old gains kept"

    def summary(self) -> str:
        """One line: what ``autotune.result`` shows."""
        old = f"kp {self.old_gains.kp:.4g}, kd {self.old_gains.kd:.4g} s"
        if self.phase is not Phase.DONE or self.tuned is None:
            return f"{self.phase.value} ({self.reason}): {self.message}; old gains kept ({old})"
        m, tu = self.tuned.fit.model, self.tuned
        return (f"done: kp {tu.gains.kp:.4g}, kd {tu.gains.kd:.4g} s (were {old}); identified K {m.K:.5f} 1/s, T {m.T:.1f} s, "
                f"fit {tu.fit.fit_rate:.1f} %; disturbance {math.degrees(tu.disturbance.std):.4f} deg/s "
                f"({'tuned with' if tu.disturbed else 'calm model'}); bump {math.degrees(self.bump):.3f} deg; "
                f"identify and tune {tu.wall:.1f} s wall")


@dataclass(frozen=True)
class Order:
    """The answer to a state: the rudder order [rad] and, once the switch ends, the gains the autopilot now holds."""

    command: float
    gains: Optional[PDGains] = None


@dataclass(frozen=True)
class Status:
    """What the bridge shows: the phase, a line on where it is, the result once ended, and a counter of changes."""

    phase: Phase
    detail: str
    result: Optional[AutotuneResult]
    version: int


class Autotune:
    """The autotune state machine (module docstring).

    Parameters
    ----------
    known : OreCarrierParams
        The vessel's known parameters (length, speed, steering gear, energy-loss coefficients); its
        Nomoto coefficients are not used.
    settings : AutotuneSettings
    sample_period : float
        Control period [s].
    executor : concurrent.futures.Executor, optional
        Where identification and tuning run; None: at once, inside the state that ends the zigzag
        (deterministic: scripts and tests).
    job : callable
        ``job(record, known, settings, progress) -> Tuned`` (default :func:`identify_and_tune`).
    """

    def __init__(self, known, settings: AutotuneSettings = AutotuneSettings(), sample_period: float = 0.1,
                 executor: Optional[Executor] = None, job: Callable = identify_and_tune):
        self.known = known
        self.settings = settings
        self.dt = sample_period
        self.executor = executor
        self.job = job
        self.phase = Phase.IDLE
        self.detail = "never run"
        self.result: Optional[AutotuneResult] = None
        self.version = 0
        self.old: Optional[PDGains] = None
        self.course = 0.0
        self.t_start = math.nan
        self._law: Optional[Zigzag] = None
        self._rows: list = []
        self._end: Optional[float] = None
        self._future: Optional[Future] = None
        self._progress = Progress()
        self._tuned: Optional[Tuned] = None
        self._s = 0.0
        self._bump = 0.0

    @property
    def active(self) -> bool:
        """The autotune decides the rudder order."""
        return self.phase in ACTIVE

    @property
    def zigzagging(self) -> bool:
        """Off the course in force on purpose (the zigzag)."""
        return self.phase is Phase.ZIGZAG

    @property
    def status(self) -> Status:
        return Status(self.phase, self.detail, self.result, self.version)

    def _enter(self, phase: Phase, detail: str) -> None:
        if (phase, detail) != (self.phase, self.detail):
            self.phase, self.detail = phase, detail
            self.version += 1

    # ---- events ------------------------------------------------------------------------------------------------
    def start(self, t: float, course: float, gains: PDGains) -> None:
        """Ordered at sim time ``t`` [s], the course in force ``course`` [rad] and the gains in force ``gains``.

        Raises
        ------
        RuntimeError
            An autotune is already running.
        """
        if self.active:
            raise RuntimeError(f"an autotune is already running ({self.phase.value})")
        self.old, self.course, self.t_start = gains, course, t
        self._law, self._rows, self._end, self._future, self._tuned = None, [], None, None, None
        self._progress = Progress()
        self._s, self._bump = 0.0, 0.0
        self.result = None
        self._enter(Phase.STEADYING, f"steadying on {math.degrees(course) % 360.0:05.1f} deg")

    def abort(self, t: float, why: str) -> None:
        """Stop now: the old gains are back (the worker, if running, stops at its next generation)."""
        if self.active:
            self._progress.cancel.set()
            self._end_with(Phase.ABORTED, why, f"aborted at t = {t:.1f} s", t)

    def course_ordered(self, t: float, course: float) -> None:
        """A new course in force: it aborts a steadying or a zigzag, which are about the old course; later phases steer the new one."""
        if self.phase in ON_OLD_COURSE:
            self.abort(t, f"course {math.degrees(course) % 360.0:05.1f} deg ordered during the {self.phase.value}")

    def state(self, t: float, heading: float, rate: float, rudder: float, pd: Callable[[PDGains], float]) -> Order:
        """A gyro state: heading [rad], yaw rate [rad/s], rudder angle [rad] at sim time ``t`` [s]; the rudder order.

        ``pd(gains)`` is the PD order for this state with ``gains`` (the autopilot's law on its
        course in force, :func:`ship_autopilot.pd.autopilot_command`).
        """
        assert self.old is not None, "state() before start()"
        if self.phase is Phase.STEADYING:
            error = float(wrap_to_pi(heading - self.course))
            if abs(error) > self.settings.steady_error or abs(rate) > self.settings.steady_rate:
                return Order(pd(self.old))
            self._law = Zigzag(self.settings.zigzag, self.course)
            self._enter(Phase.ZIGZAG, self._zigzag_detail())
        if self.phase is Phase.ZIGZAG:
            return Order(self._zigzag(t, heading, rate, rudder, pd))
        if self.phase in (Phase.IDENTIFYING, Phase.TUNING):
            self._poll(t)
            if self.phase is not Phase.SWITCHING:
                return Order(pd(self.old))
        if self.phase is Phase.SWITCHING:
            return self._switch(t, pd)
        return Order(pd(self.old))

    # ---- phases ------------------------------------------------------------------------------------------------
    def _zigzag_detail(self) -> str:
        spec = self.settings.zigzag
        done = len(self._law.reversal_times) if self._law else 0
        return f"zigzag {math.degrees(spec.rudder):.0f}/{math.degrees(spec.heading):.0f}: {done} of {spec.reversals} reversals"

    def _zigzag(self, t: float, heading: float, rate: float, rudder: float, pd) -> float:
        law = self._law
        command = law.command(t, heading)
        self._rows.append((t, heading, rate, rudder))
        self._enter(Phase.ZIGZAG, self._zigzag_detail())
        if law.done and self._end is None:
            first, last = law.reversal_times[0], law.reversal_times[-1]
            self._end = last + self.settings.settle * (last - first) / max(law.spec.reversals - 1, 1)
        if self._end is not None and t >= self._end - 1e-9:
            self._submit(t)
            return pd(self.old)  # the zigzag's last state: the old gains steer back (also if the record was refused)
        return command

    def _submit(self, t: float) -> None:
        rows = np.array(self._rows)
        self._rows = []
        missed = int(np.sum(np.round(np.diff(rows[:, 0]) / self.dt) - 1))
        if missed or not np.all(np.isfinite(rows[:, 3])):  # the fit takes one sample per control period, each with its rudder angle
            why = f"{missed} states missing from the zigzag's record" if missed else "states without the rudder angle"
            self._end_with(Phase.REFUSED, "incomplete", why, t)
            return
        self._enter(Phase.IDENTIFYING, f"identifying Nomoto's model from {len(rows)} samples")
        if self.executor is None:
            self._future = Future()
            try:
                self._future.set_result(self._work(rows, self._progress))
            except Exception as exc:  # noqa: BLE001 - handed to _poll, as an executor's future would
                self._future.set_exception(exc)
        else:
            self._future = self.executor.submit(self._work, rows, self._progress)
        self._poll(t)

    def _work(self, rows: np.ndarray, progress: Progress):
        """In the worker: the record (the identification's module is imported here, not in the thread that steers), then the job."""
        from ship_autopilot.identify import ManoeuvreRecord

        if self.executor is not None:
            _yield_to_the_steering()

        return self.job(ManoeuvreRecord(self.dt, rows[:, 1], rows[:, 2], rows[:, 3]), self.known, self.settings, progress)

    def _poll(self, t: float) -> None:
        future = self._future
        if not future.done():
            if self._progress.phase is Phase.TUNING:
                self._enter(Phase.TUNING, f"tuning: generation {self._progress.generation} of {self.settings.generations}")
            return
        from ship_autopilot.identify import IdentificationRefused  # imported by the worker by now

        try:
            self._tuned = future.result()
        except IdentificationRefused as exc:
            self._end_with(Phase.REFUSED, exc.reason, str(exc), t)
            return
        except Cancelled:
            return  # the abort has said so already
        except Exception as exc:  # noqa: BLE001 - a failed tuning keeps the old gains, and says why
            self._end_with(Phase.REFUSED, "failed", f"{type(exc).__name__}: {exc}", t)
            return
        g = self._tuned.gains
        self._enter(Phase.SWITCHING, f"switching to kp {g.kp:.4g}, kd {g.kd:.4g} s: 0 %")

    def _switch(self, t: float, pd) -> Order:
        old, new = self.old, self._tuned.gains

        def blend(s: float) -> PDGains:
            return PDGains(kp=old.kp + s * (new.kp - old.kp), kd=old.kd + s * (new.kd - old.kd))

        before = pd(blend(self._s))
        gap = abs(pd(new) - pd(old))
        step = self.dt / self.settings.blend_time
        if gap > 0.0:
            step = min(step, self.settings.bump_tolerance / gap)
        self._s = min(1.0, self._s + step)
        command = pd(blend(self._s)) if self._s < 1.0 else pd(new)
        self._bump = max(self._bump, abs(command - before))
        if self._s < 1.0:
            self._enter(Phase.SWITCHING, f"switching to kp {new.kp:.4g}, kd {new.kd:.4g} s: {100 * self._s:.0f} %")
            return Order(command)
        self._end_with(Phase.DONE, "", "new gains in force", t)
        return Order(command, gains=new)

    def _end_with(self, phase: Phase, reason: str, message: str, t: float) -> None:
        self.result = AutotuneResult(phase, reason, message, self.old, self._tuned if phase is Phase.DONE else None, self._bump, self.t_start, t)
        self._enter(phase, self.result.headline())


#: Overshoot read as none when judging a course change [rad]: paper 1's ``Mp <= 0`` (eq. 7) at a hundredth of a degree,
#: a tenth of a gyro display's resolution. Gains tuned on an identified model sit on the tuner's overshoot boundary
#: (1e-6 deg, :data:`ship_autopilot.tuning.OVERSHOOT_ZERO`), so on the ship itself they pass it by some 1e-4 deg.
OVERSHOOT_RESOLUTION = 0.01 * DEG


def constraints_met(vessel, metrics, change: float) -> dict:
    """Paper 1's constraints (eqs. 7-9) on one course change's metrics: ``{name: met}``.

    ``overshoot``: at most :data:`OVERSHOOT_RESOLUTION`; ``rise`` and ``settling``: within the
    limits of :func:`ship_autopilot.tuning.time_limits` (100 s and 240 s up to 30 deg).
    """
    from ship_autopilot.tuning import time_limits

    rise, settle = time_limits(vessel, np.array([change]))
    return {"overshoot": bool(metrics.overshoot <= OVERSHOOT_RESOLUTION), "rise": bool(metrics.rise_time <= rise[0]),
            "settling": bool(metrics.settling_time <= settle[0])}


# ---- a ROS-free sea trial: the autopilot's core with its autotune, the plant's vessel in a loop ------------------

@dataclass(frozen=True)
class Trial:
    """A sailed trial: the record at the control period, the autotune's outcome, and the course change after it.

    Attributes
    ----------
    t, heading, yaw_rate, rudder, order : ndarray
        Sim time [s], heading [rad] (unwrapped), yaw rate [rad/s], rudder angle and order [rad].
    result : AutotuneResult or None
        None: no autotune was sailed.
    t_change : float
        Sim time of the course change [s].
    change : StepMetrics
        Paper 1's metrics of the change (:func:`ship_autopilot.metrics.step_metrics`) over ``window``.
    gains : PDGains
        The gains that steered the change.
    """

    t: np.ndarray
    heading: np.ndarray
    yaw_rate: np.ndarray
    rudder: np.ndarray
    order: np.ndarray
    result: Optional[AutotuneResult]
    t_change: float
    change: object
    gains: PDGains


def sea_trial(vessel, gains: PDGains, settings: Optional[AutotuneSettings] = None, change: float = 30.0 * DEG, window: float = 400.0,
              steady: float = 0.05 * DEG, t_max: float = 20000.0) -> Trial:
    """Sail ``vessel`` (an :class:`ship_sim.ore_carrier.OreCarrier`) with the autopilot's core from rest on course 0.

    With ``settings`` an autotune is ordered at t = 0; once it has ended and the heading error is
    within ``steady`` [rad] (and the yaw rate within ``steady`` per 100 s), the course ``change``
    [rad] is ordered and sailed for ``window`` [s] (the tuner's step-response length). Without, the
    change is ordered at t = 0: the shipped gains' response from rest, as the tuner measures it.
    The worker runs inside the state that ends the zigzag, so the trial is deterministic.
    """
    from ship_autopilot.core import AutopilotCore
    from ship_autopilot.metrics import step_metrics
    from ship_base.units import NS

    dt = vessel.sample_period
    i_yaw, i_steer = vessel.joint_names.index("yaw"), vessel.joint_names.index(vessel.steering_joint)
    core = AutopilotCore(gains, vessel.steering_limit, sample_period=dt)
    core.set_course(0.0, 0)
    if settings is not None:
        core.autotune = Autotune(vessel.params, settings, dt)
    x = vessel.initial_state(0.0)
    n = int(round(t_max / dt))
    rows = np.empty((n + 1, 5))
    t_change, k_end = (0.0, int(round(window / dt))) if settings is None else (math.nan, n)
    for k in range(n + 1):
        t = k * dt
        position, velocity = vessel.joint_state(t, x)
        heading, rate, rudder = float(position[i_yaw]), float(velocity[i_yaw]), float(position[i_steer])
        if k == 0 and settings is None:
            core.set_course(change % (2 * math.pi), 0)
        if k == 1 and settings is not None:  # once engaged: the first state gave the core its heading
            reason = core.start_autotune()
            if reason:
                raise ValueError(f"autotune refused: {reason}")
        reply = core.state(k * int(round(dt * NS)), heading, rate, rudder=rudder)
        rows[k] = (t, heading, rate, rudder, reply.command)
        if (math.isnan(t_change) and k > 1 and not core.autotune.active and abs(wrap_to_pi(heading)) <= steady and abs(rate) <= steady / 100.0):
            t_change, k_end = t + dt, min(n, k + 1 + int(round(window / dt)))
            core.set_course(change % (2 * math.pi), int(round(t_change * NS)))
        if k >= k_end:
            break
        x = vessel.step(t, x, (reply.command,))
    if math.isnan(t_change):
        raise RuntimeError(f"the trial did not reach its course change in {t_max:g} s")
    t, psi, r, delta, order = rows[: k + 1].T
    psi = np.unwrap(psi)
    metrics = step_metrics(t, psi, r, delta, 0.0, change, t_change, vessel.time_scale, vessel.energy_loss)
    result = core.autotune.result if core.autotune is not None else None
    return Trial(t, psi, r, delta, order, result, t_change, metrics, core.gains)
