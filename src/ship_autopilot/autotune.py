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
   coefficients (:func:`ship_autopilot.retune.tuning_params`), with the yaw-rate disturbance measured from the fit's
   residual where it is above :attr:`AutotuneSettings.disturbance_floor`
   (:func:`ship_autopilot.retune.measured_disturbance`), and paper 1's RCGA tunes the PD gains on it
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

import math
from concurrent.futures import Executor, Future
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ship_autopilot.pd import PDGains
from ship_autopilot.retune import AutotuneSettings, Cancelled, Phase, Progress, Tuned, identify_and_tune, yield_to_the_steering
from ship_autopilot.zigzag import Zigzag
from ship_base.units import wrap_to_pi

#: Phases in which the autotune decides the rudder order.
ACTIVE = (Phase.STEADYING, Phase.ZIGZAG, Phase.IDENTIFYING, Phase.TUNING, Phase.SWITCHING)
#: Phases about the course in force when the autotune was ordered (a new course order aborts them).
ON_OLD_COURSE = (Phase.STEADYING, Phase.ZIGZAG)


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
            yield_to_the_steering()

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
