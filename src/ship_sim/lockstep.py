"""The plant's stepper, ROS-free: who waits for whom, lockstep and live stepping, the watchdogs.

:class:`PlantProtocol` is a state machine fed with events (the graph connected, a command came from
a controller, a user's order, the autopilot announced a course, wall time passed, a live tick) that
returns decisions for the plant node to carry out, in order (:class:`Integrate` the plant one period,
:class:`PublishState`, :class:`SendOrder`, :class:`Log`, :class:`Finished`). It holds no vessel
state and no ROS object, so every rule below is unit-tested in microseconds
(``tests/test_lockstep.py``) and the node is plumbing around it and the plant's transition
(:mod:`ship_sim.plant`). Which commands are taken and what the actuators get is the arbiter's
(:mod:`ship_sim.arbitration`); the course in force is the console's (:mod:`ship_sim.console`).

Lockstep (scenarios)
    The state of step k goes out; the plant integrates one control period only when every
    controller of the run still waited for has answered with a command stamped with that state's
    stamp. A controller that does not answer within ``answer_timeout`` wall seconds is counted
    (its last contribution held); after ``lost_after`` such steps in a row it is no longer waited
    for (``controller_lost``), and it is re-admitted when it answers the current step again.
    The scenario's officer orders a course through the console before the state of its step, and
    that state waits for the autopilot's acknowledgement: its announcement on
    ``/autopilot/set_course`` stamped with the order's stamp (so the change applies on the same step
    in every run). The recorder is not waited for: it is passive, and the per-step writers keep every
    sample it has not acknowledged (:class:`ship_msgs.topic.Qos`).
Live
    A wall timer ticks; each tick integrates one period with the latest contributions and
    publishes the new state.
Both
    - A command the arbiter refuses is counted by its reason and alarmed (``rejected_input``);
      the alarm clears after ``rejected_clear`` sim seconds without one.
    - Every contribution has a watchdog: silent for ``command_hold`` sim seconds, it returns to
      neutral (``command_timeout/<role>``).
    - Every order of the console goes out at once on ``/console/course_order``. The plant reads
      nothing it writes.

Times: ``now`` is wall time [s] (``time.monotonic()``), stamps are integer sim nanoseconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional, Union

from ship_base.alarms import AlarmName, AlarmPanel, Level
from ship_base.units import NS
from ship_msgs import topics as T
from ship_sim.arbitration import Arbiter
from ship_sim.console import Console
from ship_sim.scenario import SetpointEvent


@dataclass(frozen=True)
class PlantRun:
    """How the plant runs: schedule, mode and who to wait for.

    Attributes
    ----------
    lockstep : bool
        Lockstep (True) or live wall-clock stepping (False).
    duration : float or None
        Sim time to run [s]; None runs until shut down.
    rtf : float
        Real-time factor in live mode.
    controllers : tuple of str
        Roles of the run: the plant waits for them in lockstep and takes commands only from them.
    setpoints : tuple of SetpointEvent
    initial_heading : float
        [rad]
    answer_timeout : float
        Wall seconds to wait for a controller's answer before holding its last command. Longer
        than Fast DDS's reliable-repair cycle (3 s heartbeat): measured here, on a loaded machine a
        state message can take over 2 s to be repaired, and a shorter timeout then changes the run.
    start_timeout : float
        Wall seconds to wait for the graph to connect before giving up.
    settle : float
        Wall seconds to wait after the connection is seen, so that every reader has discovered
        every writer too (matching is seen at the writer first).
    command_hold : float
        Sim seconds a silent controller's last command is held before its contribution returns to
        neutral (rudder midships, fins and pods zero).
    lost_after : int
        Consecutive unanswered lockstep steps after which the plant stops waiting for a controller
        (it is re-admitted when it answers the current step again).
    max_lead : float
        Sim seconds a command's stamp may be ahead of the plant (no controller answers the future).
    max_age : float
        Sim seconds a live command may be old.
    rejected_clear : float
        Sim seconds without a rejected command before that alarm clears.
    max_catch_up : int
        Live: most periods one late tick integrates to catch up with the wall clock.
    """

    lockstep: bool = True
    duration: Optional[float] = None
    rtf: float = 1.0
    controllers: tuple[str, ...] = (T.AUTOPILOT,)
    setpoints: tuple[SetpointEvent, ...] = ()
    initial_heading: float = 0.0
    answer_timeout: float = 6.0
    start_timeout: float = 30.0
    settle: float = 0.5
    command_hold: float = 5.0
    lost_after: int = 2
    max_lead: float = 1.0
    max_age: float = 10.0
    rejected_clear: float = 10.0
    max_catch_up: int = 20


# ---- decisions ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Integrate:
    """Advance the plant one control period from ``t_ns`` with commands ``u`` (vessel command order) [rad]."""

    t_ns: int
    u: tuple[float, ...]


@dataclass(frozen=True)
class PublishState:
    """Publish the state at ``t_ns`` (and ``/clock``, the human edge, the alarms due)."""

    t_ns: int


@dataclass(frozen=True)
class SendOrder:
    """Publish ``course`` [rad] on ``/console/course_order`` stamped ``t_ns``: the console's course in force."""

    course: float
    t_ns: int


@dataclass(frozen=True)
class StartLive:
    """Start the live wall timer: one tick every ``period`` wall seconds."""

    period: float


@dataclass(frozen=True)
class Log:
    """A line for the node's log."""

    level: Level
    text: str


@dataclass(frozen=True)
class Finished:
    """The run is over (end of the scenario, or the graph never connected)."""

    complete: bool


Decision = Union[Integrate, PublishState, SendOrder, StartLive, Log, Finished]


@dataclass
class PlantStats:
    """What happened during the run, for the summary."""

    steps: int = 0
    timeouts: dict[str, int] = field(default_factory=dict)
    rejected: int = 0
    rejected_by_reason: dict[str, int] = field(default_factory=dict)
    orders: int = 0  # the console's orders: the officer's and the users' setpoints it took
    nmea_orders: int = 0  # of which from the NMEA gateway (/nmea/course_order)
    wall_start: float = 0.0
    wall_end: float = 0.0


class PlantProtocol:
    """The plant's protocol as a state machine (see the module docstring).

    Parameters
    ----------
    run : PlantRun
    sample_period : float
        Control period [s].
    command_names : tuple of str
        The vessel's actuators, in the order of ``u``.
    owned : dict
        ``{role: actuators it may command}`` for every declared controller.
    now : float
        Wall time at creation [s] (start timeout).
    """

    def __init__(self, run: PlantRun, sample_period: float, command_names: tuple[str, ...], owned: dict[str, tuple[str, ...]], now: float):
        self.run = run
        self.dt_ns = int(round(sample_period * NS))
        self.arbiter = Arbiter(run.controllers, owned, command_names, run.max_lead, None if run.lockstep else run.max_age, run.command_hold)
        self.console = Console(run.setpoints)
        self.k = 0
        self.pending: set[str] = set()
        self.deadline = math.inf
        self.started = False
        self.done = False
        self.stats = PlantStats(timeouts={c: 0 for c in run.controllers})
        self.panel = AlarmPanel("plant")
        self.lost: set[str] = set()
        self.missed = {c: 0 for c in run.controllers}
        self._created = now
        self._connected_at: Optional[float] = None
        self._published = False  # live: the state at t = 0 is out
        self._last_rejected_ns: Optional[int] = None
        self._last_nmea_ns = -1  # stamp of the last NMEA order taken
        self._end_ns = None if run.duration is None else int(round(run.duration * NS))

    # ---- time ----------------------------------------------------------------------------
    @property
    def t_ns(self) -> int:
        return self.k * self.dt_ns

    @property
    def t(self) -> float:
        return self.t_ns / NS

    def at_end(self) -> bool:
        """True once the state at t = duration has been published: nothing more to integrate."""
        return self._end_ns is not None and self.t_ns >= self._end_ns

    # ---- wall-time events ----------------------------------------------------------------
    def poll(self, now: float, connected: bool) -> list[Decision]:
        """Wall time passed (the node calls this every few tens of ms): start-up and deadlines.

        ``connected``: every controller of the run (and the recorder) reads the state.
        """
        out: list[Decision] = []
        if self.done:
            return out
        if not self.started:
            if connected and self._connected_at is None:
                self._connected_at = now
            if self._connected_at is not None and now - self._connected_at >= self.run.settle:
                self.started = True
                self.stats.wall_start = now
                out.append(Log(Level.OK, f"graph connected; starting {'lockstep' if self.run.lockstep else 'live'} run"))
                if self.run.lockstep:
                    out += self._begin_step(now)
                    out += self._run_on(now)
                else:
                    out.append(StartLive(self.dt_ns / NS / self.run.rtf))
            elif now - self._created > self.run.start_timeout:
                out.append(Log(Level.ERROR, f"the graph did not connect within {self.run.start_timeout:g} s"))
                out += self._finish(now, complete=False)
            return out
        if self.run.lockstep and now > self.deadline:
            if self.console.awaiting_ack is not None:
                out.append(Log(Level.WARN, f"no acknowledgement of the course setpoint within {self.run.answer_timeout:g} s at "
                                           f"t={self.t:.2f} s; going on"))
                self.console.awaiting_ack = None
                out += self._publish(now)
            elif self.pending:
                for role in sorted(self.pending):
                    self.stats.timeouts[role] += 1
                    self.missed[role] += 1
                    out.append(Log(Level.WARN, f"{role} did not answer step {self.k} (t={self.t:.2f} s) within "
                                               f"{self.run.answer_timeout:g} s; holding its last command"))
                    if self.missed[role] >= self.run.lost_after:
                        self.lost.add(role)
                        self.panel.raise_(f"{AlarmName.CONTROLLER_LOST}/{role}", f"{role} silent for {self.missed[role]} steps: no longer waited for",
                                          Level.ERROR, controller=role)
                        out.append(Log(Level.ERROR, f"{role} lost: running on without it until it answers again"))
                self.pending.clear()
                out += self._advance(now)
            out += self._run_on(now)
        return out

    def live_tick(self, now: float) -> list[Decision]:
        """The live timer fired: the periods due by the wall clock, each integrated and its state published.

        Live time is anchored to the wall clock at the start (``rtf`` sim seconds per wall second):
        a tick that comes late (the node was busy, say, with a flood of messages) integrates the
        periods it missed, up to ``max_catch_up`` at once, each with the commands in force, so the
        real-time factor holds over any second instead of sagging with every delay.
        """
        out: list[Decision] = []
        if self.done:
            return out
        due = int((now - self.stats.wall_start) * self.run.rtf * NS // self.dt_ns) + 1  # states due since the start
        published = self.k + 1 if self._published else 0
        for _ in range(max(0, min(due - published, self.run.max_catch_up))):
            if self._published:
                if self.at_end():
                    return out + self._finish(now)
                out.append(self._integrate())
            self._published = True
            for event in self.console.due(self.t_ns):
                out += self._order(event.course)
            out += self._publish(now)
        return out

    # ---- message events ------------------------------------------------------------------
    def command(self, now: float, role: str, stamp_ns: int, contribution: dict[str, float]) -> list[Decision]:
        """A well-formed command from ``role`` (names and values already validated against the contract)."""
        out: list[Decision] = []
        refusal = self.arbiter.refusal(role, stamp_ns, contribution, self.t_ns)
        if refusal is not None:
            return self.reject(role, refusal.reason, refusal.text)
        current = stamp_ns == self.t_ns
        if self.run.lockstep and self.started and not current and role not in self.lost:
            return out  # an answer to another step (late or early): not this step's command
        self.arbiter.take(role, stamp_ns, contribution, self.t_ns)
        self.missed[role] = 0
        self.panel.clear(f"{AlarmName.COMMAND_TIMEOUT}/{role}", f"{role} commanding again")
        if role in self.lost and (current or not self.run.lockstep):
            self.lost.discard(role)
            self.panel.clear(f"{AlarmName.CONTROLLER_LOST}/{role}", f"{role} back")
            out.append(Log(Level.OK, f"{role} answers again at t={self.t:.2f} s"))
        if self.run.lockstep and role in self.pending:
            self.pending.discard(role)
            if not self.pending:
                out += self._advance(now)
                out += self._run_on(now)
        return out

    def reject(self, source: str, reason: str, text: str, alarm: str = AlarmName.REJECTED_INPUT, what: str = "command from ") -> list[Decision]:
        """An input refused (malformed in the node, or by a rule here): counted exactly and alarmed; nothing changes.

        ``alarm``: ``rejected_input``, or ``foreign_input`` for a message without the graph's tag (not its own);
        ``what``: the kind of input, for the texts (a command, a course setpoint).
        """
        self.stats.rejected += 1
        self.stats.rejected_by_reason[reason] = self.stats.rejected_by_reason.get(reason, 0) + 1
        self._last_rejected_ns = self.t_ns
        self.panel.raise_(alarm, f"rejected {what}{source}: {text}", Level.WARN, count=self.stats.rejected)
        return [Log(Level.WARN, f"rejected {what}{source}: {text}; keeping the last good one")]

    def setpoint(self, course: float) -> list[Decision]:
        """A user's valid setpoint [rad] on ``/bridge/course_setpoint``: the console's course in force, ordered at once.

        Every valid setpoint is an order, whatever its value (the same course again, a route leg's
        course): nothing the graph writes comes back on this topic.
        """
        return self._order(course)

    def nmea_order(self, course: float, stamp_ns: int) -> list[Decision]:
        """An order of the NMEA gateway [rad] (an HTC's heading, on its signed ``/nmea/course_order``): as a user's setpoint.

        Refused as a replay when stamped before the last one taken (a past order of the gateway's sent again).
        """
        if stamp_ns < self._last_nmea_ns:
            return self.reject(T.NMEA_ORDER.name, "replay", f"stamp {stamp_ns / NS:.3f} s is before that of the last NMEA order "
                                                            f"taken, {self._last_nmea_ns / NS:.3f} s", what="order on ")
        self._last_nmea_ns = stamp_ns
        self.stats.nmea_orders += 1
        return self._order(course)

    def announced(self, now: float, course: float, stamp_ns: int) -> list[Decision]:
        """The autopilot announced the course it steers [rad], stamped ``stamp_ns`` (``/autopilot/set_course``).

        In lockstep, the announcement stamped with the stamp of the officer's order that the plant
        awaits is that order's acknowledgement: the state of its step goes out.
        """
        if self.console.acknowledged(stamp_ns):
            return self._publish(now) + self._run_on(now)
        return []

    # ---- the lockstep cycle --------------------------------------------------------------
    def _order(self, course: float) -> list[Decision]:
        """An order (the officer's or a user's): the course in force from now, on the console's latched topic."""
        self.stats.orders += 1
        return [SendOrder(self.console.order(course), self.t_ns)]

    def _begin_step(self, now: float) -> list[Decision]:
        out: list[Decision] = []
        due = self.console.due(self.t_ns)
        for event in due:
            out += self._order(event.course)
        if due and self.run.lockstep and T.AUTOPILOT in self.run.controllers and T.AUTOPILOT not in self.lost:
            self.console.awaiting_ack = self.t_ns  # the autopilot acknowledges every order, stamped with the order's stamp
            self.deadline = now + self.run.answer_timeout
            return out
        return out + self._publish(now)

    def _publish(self, now: float) -> list[Decision]:
        out: list[Decision] = [PublishState(self.t_ns)]
        self._watch()
        if self.run.lockstep:
            self.pending = set(self.run.controllers) - self.lost
            self.deadline = now + self.run.answer_timeout
        return out

    def _ready(self) -> bool:
        """Lockstep: nothing to wait for before the next period."""
        return self.started and not self.done and not self.pending and self.console.awaiting_ack is None

    def _run_on(self, now: float) -> list[Decision]:
        """Advance while nobody is waited for (a run without controllers, or all of them lost)."""
        out: list[Decision] = []
        while self.run.lockstep and self._ready():
            out += self._advance(now)
        return out

    def _advance(self, now: float) -> list[Decision]:
        if self.at_end():
            return self._finish(now)
        return [self._integrate()] + self._begin_step(now)

    def _integrate(self) -> Integrate:
        decision = Integrate(self.t_ns, self.arbiter.vector())
        self.k += 1
        self.stats.steps += 1
        return decision

    def _finish(self, now: float, complete: bool = True) -> list[Decision]:
        if self.done:
            return []
        self.done = True
        self.stats.wall_end = now
        return [Log(Level.OK, f"run complete: {self.stats.steps} steps to t={self.t:.1f} s"), Finished(complete)]

    def _watch(self) -> None:
        """On every state: the contributions' watchdog, the rejection alarm's clearing."""
        for role in self.arbiter.expire(self.t_ns):
            self.panel.raise_(f"{AlarmName.COMMAND_TIMEOUT}/{role}", f"no command from {role} for {self.run.command_hold:g} s: "
                              "its actuators to neutral", Level.ERROR, controller=role)
        if self._last_rejected_ns is not None and self.t_ns - self._last_rejected_ns >= self.run.rejected_clear * NS:
            for alarm in (AlarmName.REJECTED_INPUT, AlarmName.FOREIGN_INPUT):
                self.panel.clear(alarm, f"no rejected input for {self.run.rejected_clear:g} s ({self.stats.rejected} rejected in all)")
            self._last_rejected_ns = None

    def summary(self, now: float) -> dict:
        """Run statistics for bringup's summary (``now``: wall time, for a run stopped before its end)."""
        wall = (self.stats.wall_end or now) - (self.stats.wall_start or now)
        return {
            "mode": "lockstep" if self.run.lockstep else "live",
            "steps": self.stats.steps,
            "sim_time_s": self.t,
            "wall_time_s": wall,
            "real_time_factor": self.t / wall if wall > 0 else None,
            "controller_timeouts": dict(self.stats.timeouts),
            "rejected_commands": self.stats.rejected,
            "rejected_by_reason": dict(self.stats.rejected_by_reason),
            "orders": self.stats.orders,
            "orders_nmea": self.stats.nmea_orders,
            "alarms_raised": dict(self.panel.raised_count),
            "controllers_lost_at_end": sorted(self.lost),
            "complete": self.done and self.at_end(),
        }
