"""The autopilot's behaviour between messages, ROS-free: engagement, course, stamps, gyro watchdog, alarms.

:class:`AutopilotCore` is fed the events the node sees (connected, a setpoint, a gyro state, a
state that failed validation) and returns what to publish. The rules (README, faults table):

- **Engagement**: the autopilot starts listening to the gyro once its command reaches its readers;
  a restarted one also waits for the course in force (the console's latched order, which DDS
  delivers to a new reader), up to ``engage_wait`` wall seconds. Without an order it then holds the
  heading it first sees, as a commercial autopilot does when engaged.
- **Course**: the console's order (``/console/course_order``, signed) is in force at once, and
  announced with the order's stamp: every order is acknowledged, changed or not (a lockstep plant
  waits for that acknowledgement).
- **Stamps**: gyro time only goes forward, by at most ``max_gap`` per state; an outlier is
  refused (counted, not answered: no plant waits for it); a new timeline (a restarted plant, a
  stall) is taken after a few agreeing stamps, with the ``time_jump`` alarm naming the cause
  (:class:`ship_base.stamps.Timeline`).
- **Gyro watchdog**: an invalid state is answered with the last command; once no valid state has
  come for ``gyro_timeout`` of sim time, midships and ``gyro_timeout`` (a ship with a dead gyro
  goes straight instead of circling on a held helm). Sim time is the states' own stamps: no
  ``/clock`` is read, so no message on it can stop or steer the autopilot.
- Every state on the timeline is answered (lockstep waits for it), stamped with the state's stamp.
- **Track mode** (:mod:`ship_autopilot.track`): a route puts the autopilot on track control. Each
  state's position (the ``north``/``east`` joints) goes to the :class:`~ship_autopilot.track.TrackPilot`,
  whose course setpoint becomes the heading the PD steers, through the same course reference. The
  drift is the integral's to take up (ILOS): a measured crab angle would put the sway's wave-frequency
  part on the heading order. The leg's course is announced at the start and at each wheel-over,
  stamped with that state's stamp. Any course order (whatever its value: the leg's course too), or
  an empty route, leaves track mode (heading mode on the course ordered, or held).
- **Autotune** (:mod:`ship_autopilot.autotune`): while one runs it decides the rudder order (the
  zigzag, then the PD with the old gains, then the blend to the new ones). A course order aborts it
  during its steadying and zigzag; a route or a change of gains by hand aborts it at any time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

from ship_autopilot.heading_filter import HeadingFilter
from ship_autopilot.pd import CourseReference, PDGains, autopilot_command
from ship_autopilot.supervision import AutopilotConfig, Supervisor
from ship_autopilot.track import Route, TrackAlarm, TrackError, TrackPilot, check_route
from ship_base.alarms import AlarmName, Level
from ship_base.stamps import Timeline
from ship_base.units import NS, wrap_to_pi

if TYPE_CHECKING:
    from ship_autopilot.autotune import Autotune

ENGAGE_WAIT = 1.0  # wall s a graph-started autopilot waits for the course in force before engaging (default)
MAX_GAP = 60.0  # s of sim time between consecutive gyro states before a stamp is an outlier


@dataclass(frozen=True)
class Reply:
    """What the node publishes after an event: a command (stamped) and/or a course to announce (stamped)."""

    command: Optional[float] = None  # steering command [rad]
    stamp_ns: int = 0
    announce: Optional[float] = None  # course now steered [rad]: an order taken, an engagement, a new leg
    announce_ns: int = 0  # the announcement's stamp: the order's, or the state's
    cross_track: Optional[float] = None  # track mode: cross-track error to the active leg [m], + to starboard


@dataclass(frozen=True)
class Nav:
    """Position and velocity over ground of one state (the ``north``/``east`` joints) [m, m/s], NED."""

    north: float
    east: float
    north_dot: float
    east_dot: float


class AutopilotCore:
    """The autopilot between messages (see the module docstring).

    Parameters
    ----------
    gains : PDGains or None
        None: no valid gains; the autopilot commands midships and raises ``no_valid_gains``.
    steering_limit : float
        Command limit [rad].
    config : AutopilotConfig
    sample_period : float
        Control period [s] (the reference model advances by it on each state).
    engage_wait : float
        Wall seconds to wait, once connected, for the course in force before engaging on the
        present heading.
    speed : float or None
        The ship's speed through the water [m/s], to check that a route's turns can be sailed
        (:func:`~ship_autopilot.track.check_route`); None: routes are not checked.
    heading_filter : HeadingFilter or None
        The wave filter :meth:`measured` steers through (None: the autopilot reads the heading and
        rate it is given, :meth:`state`).
    """

    def __init__(self, gains: Optional[PDGains], steering_limit: float, config: AutopilotConfig = AutopilotConfig(),
                 sample_period: float = 0.1, engage_wait: float = ENGAGE_WAIT, speed: Optional[float] = None,
                 heading_filter: Optional[HeadingFilter] = None):
        self.heading_filter = heading_filter
        self._measured_heading: Optional[float] = None  # the instruments' last values (read directly without a filter)
        self._measured_rate: Optional[float] = None
        self.gains = gains
        self.limit = steering_limit
        self.config = config
        self.dt = sample_period
        self.engage_wait = engage_wait
        self.sup = Supervisor(config)
        self.timeline = Timeline(max_gap=MAX_GAP, back=False)  # signed states: an older stamp is a replay
        self.reference: Optional[CourseReference] = None
        self.setpoint: Optional[float] = None
        self.heading: Optional[float] = None  # last valid gyro heading [rad]
        self.last_command = 0.0
        self.now_ns = 0  # sim time of the last accepted stamp
        self._matched_at: Optional[float] = None
        self._resync_at: Optional[float] = None
        self._foreign_at: Optional[float] = None
        self.speed = speed
        self.track: Optional[TrackPilot] = None
        self._track_started = False  # the first state of a new route is still to come
        self.autotune: Optional["Autotune"] = None  # set where the vessel can be autotuned (the node, scripts)
        self._autotune_seen = (None, 0)  # (phase, version) of the autotune's status last put on the panel
        self._guided_ns: Optional[int] = None  # stamp of the last position track control steered by
        if gains is None:
            self.sup.panel.raise_(AlarmName.NO_VALID_GAINS, "no valid gains: rudder held midships", Level.ERROR)

    @property
    def panel(self):
        return self.sup.panel

    @property
    def rejected(self) -> int:
        return self.sup.rejected

    # ---- engagement ----------------------------------------------------------------------
    def may_listen(self, now: float, matched: bool, waiting: bool = True) -> bool:
        """Whether to start reading the gyro at wall time ``now``.

        ``matched``: the command topic has its readers; ``waiting``: wait for the course in force
        (a graph-started autopilot) rather than engage at once.
        """
        if not matched:
            return False
        if self._matched_at is None:
            self._matched_at = now
        return not waiting or self.setpoint is not None or now - self._matched_at >= self.engage_wait

    # ---- course --------------------------------------------------------------------------
    def set_course(self, course: float, stamp_ns: int) -> Reply:
        """An order [rad, 0..2 pi) stamped ``stamp_ns``: in force at once, and acknowledged with that stamp.

        In track mode, any order leaves track mode for heading mode on the course ordered.
        """
        if self.track is not None:
            self._leave_track(f"course {math.degrees(course):.1f} deg ordered")
        if self.autotune is not None:
            self.autotune.course_ordered(self.now_ns / NS, course)
            self._autotune_panel()
        self.setpoint = course
        if self.heading is not None:
            self.sup.on_setpoint(float(wrap_to_pi(self.heading - course)))
        return Reply(announce=course, announce_ns=stamp_ns)

    # ---- track ---------------------------------------------------------------------------
    def set_route(self, waypoints) -> Reply:
        """A route of (north, east) waypoints [m]: track mode from the next state; empty: leave track mode.

        A route this autopilot cannot sail (no track settings, two waypoints alike, a turn with no
        room for its wheel-over) is counted, alarmed and ignored: the mode and course stay.
        """
        if len(waypoints) == 0:
            if self.track is not None:
                self._leave_track("empty route")
                return Reply(announce=self.setpoint, announce_ns=self.now_ns)
            return Reply()
        params = self.config.track
        if params is None:
            self.reject("route", "this autopilot's settings have no track block (track control not configured)")
            return Reply()
        try:
            route = Route(waypoints)
            if self.speed is not None:
                check_route(route, params, self.speed)
        except TrackError as exc:
            self.reject("route", str(exc))
            return Reply()
        self._clear_track_alarms("new route")
        self.abort_autotune("a route was given")
        self.track = TrackPilot(route, params, self.config.track_limits, panel=self.panel)
        self._track_started = True
        self._guided_ns = None
        return Reply()

    def _leave_track(self, why: str) -> None:
        self.track = None
        self._clear_track_alarms(f"track mode left: {why}")

    def _clear_track_alarms(self, why: str) -> None:
        for name in (TrackAlarm.CROSS_TRACK, TrackAlarm.COURSE_DIFFERENCE, TrackAlarm.WHEEL_OVER_PRE_WARNING, TrackAlarm.END_OF_TRACK):
            self.panel.clear(name, why)

    def _guide(self, now: float, nav: Nav) -> tuple[Optional[float], float]:
        """Track control at one state: (leg course to announce or None, cross-track error [m]); sets the setpoint."""
        assert self.track is not None
        cog = math.atan2(nav.east_dot, nav.north_dot) % (2 * math.pi)
        sog = math.hypot(nav.north_dot, nav.east_dot)
        # the periods since the last position: one with the plant's state, a GNSS receiver's second with the instruments'
        periods = 1 if self._guided_ns is None else max(1, round((self.now_ns - self._guided_ns) / (self.dt * NS)))
        self._guided_ns = self.now_ns
        d = self.track.update(now, nav.north, nav.east, cog, sog, self.dt * periods)
        announce = None
        if d.switched or self._track_started:
            announce = self.track.route.leg(d.leg).alpha % (2 * math.pi)
            self._track_started = False
            if self.heading is not None:
                self.sup.on_setpoint(float(wrap_to_pi(self.heading - d.course_setpoint)))
        self.setpoint = d.course_setpoint
        return announce, d.cross_track

    def reject(self, what: str, reason: str) -> None:
        """An input that failed validation: counted and alarmed; nothing changes."""
        self.sup.on_rejected(self.now_ns / NS, what, reason)

    # ---- gyro ----------------------------------------------------------------------------
    def state(self, stamp_ns: int, heading: float, rate: float, nav: Optional[Nav] = None, rudder: float = math.nan) -> Reply:
        """A valid gyro state (heading [rad], rate [rad/s]) stamped ``stamp_ns``: the command that answers it.

        ``nav``: the state's position and velocity over ground; track mode steers by it (a state
        without it holds the last course setpoint). ``rudder``: the steering angle [rad], which an
        autotune records.
        """
        verdict = self.timeline.check(stamp_ns)
        if not verdict.accepted:
            return self._off_timeline(verdict.reason)
        if verdict.resync:
            self._resynchronised(verdict.reason)
        now = stamp_ns / NS
        self.now_ns = stamp_ns
        self.heading = heading
        announce = None
        cross_track = None
        if self.track is not None and nav is not None:
            announce, cross_track = self._guide(now, nav)
        if self.setpoint is None:
            announce = self.set_course(heading % (2 * math.pi), stamp_ns).announce  # engage on the present heading
        zigzag = self.autotune is not None and self.autotune.zigzagging  # off heading on purpose: no off-heading alarm
        self.sup.on_valid_state(now, 0.0 if zigzag else float(wrap_to_pi(heading - self.setpoint)))
        if self.reference is None:
            self.reference = CourseReference(heading)
        if self.gains is None:
            command = 0.0
        else:
            reference = self.reference
            command, self.reference = autopilot_command(heading, rate, self.setpoint, self.reference, self.gains, self.limit,
                                                        self.config.turn_rate, self.dt)
            if self.autotune is not None and self.autotune.active:
                command = self._autotune_order(now, heading, rate, rudder, reference)
        self.last_command = command
        self._tick(now)
        return Reply(command=command, stamp_ns=stamp_ns, announce=announce, announce_ns=stamp_ns, cross_track=cross_track)

    def measured(self, stamp_ns: int, heading: Optional[float], rate: Optional[float], steering: float,
                 nav: Optional[Nav] = None) -> Reply:
        """What the instruments give at ``stamp_ns``, through the wave filter: the command that answers it.

        ``heading`` [rad] and ``rate`` [rad/s] as the compass and the rate-of-turn sensor give them, None
        for no new value; ``steering``: the steering angle the actuator has now [rad]. The PD steers on
        the filter's low-frequency heading and yaw rate (:meth:`state`); without a filter, on the
        instruments' last values (before the instruments have given them: the held command).
        """
        if heading is not None:
            self._measured_heading = heading
        if rate is not None:
            self._measured_rate = rate
        if self.heading_filter is None:
            if self._measured_heading is None or self._measured_rate is None:
                return self._unmeasured(stamp_ns)
            return self.state(stamp_ns, self._measured_heading, self._measured_rate, nav, rudder=steering)
        estimate = self.heading_filter.measure(stamp_ns, heading, rate, steering)
        if estimate is None:
            return self._unmeasured(stamp_ns)
        self._monitor(stamp_ns)
        return self.state(stamp_ns, estimate[0], estimate[1], nav, rudder=steering)

    def _monitor(self, stamp_ns: int) -> None:
        """The heading monitor's alarm, while the filter steers on the rate of turn: the compass lost (no value for
        ``gyro_timeout``) or left out for its disagreement with the rate of turn (:class:`~ship_autopilot.heading_filter.HeadingMonitor`)."""
        hf = self.heading_filter
        silent = (stamp_ns - hf.compass_ns) / NS
        monitor = hf.monitor
        if silent >= self.config.gyro_timeout:
            why = f"no compass heading for {silent:.1f} s"
        elif monitor is not None and monitor.doubted:
            why = f"compass and rate of turn disagree by {math.degrees(monitor.discrepancy):+.1f} deg over {monitor.window:g} s"
        else:
            self.panel.clear(AlarmName.HEADING_MONITOR, "compass back, agreeing with the rate of turn")
            return
        self.panel.raise_(AlarmName.HEADING_MONITOR, f"{why}: steering on the rate of turn", Level.ERROR)

    def _unmeasured(self, stamp_ns: int) -> Reply:
        """A state before the instruments gave a heading (their latency at the start): answered with the held command."""
        verdict = self.timeline.check(stamp_ns)
        if not verdict.accepted:
            return self._off_timeline(verdict.reason)
        self.now_ns = stamp_ns
        return Reply(command=self.last_command, stamp_ns=stamp_ns)

    def invalid_state(self, stamp_ns: int, reason: str) -> Reply:
        """A gyro state that failed validation: answered with the held command, midships once the gyro is stale."""
        verdict = self.timeline.check(stamp_ns)
        if not verdict.accepted:
            return self._off_timeline(f"{reason}; {verdict.reason}")
        if verdict.resync:
            self._resynchronised(verdict.reason)
        self.now_ns = stamp_ns
        return self._hold(stamp_ns, reason)

    def _off_timeline(self, reason: str) -> Reply:
        """A state whose stamp is off the gyro's timeline (a stale duplicate, a forged or corrupt stamp): counted and
        alarmed, not answered (no plant waits for a step that is not its current one), and sim time does not move."""
        self.sup.on_rejected(self.now_ns / NS, "gyro state", reason)
        return Reply()

    def _hold(self, stamp_ns: int, reason: str) -> Reply:
        self.sup.on_rejected(self.now_ns / NS, "gyro state", reason)
        command = 0.0 if self.sup.gyro_stale(self.now_ns / NS) else self.last_command
        self.last_command = command
        return Reply(command=command, stamp_ns=stamp_ns)

    def reconfigure(self, gains: Optional[PDGains], config: AutopilotConfig) -> None:
        """New gains and settings, in force from the next state (the course reference keeps its state).

        Gains other than those in force abort a running autotune: the officer has taken over.
        """
        if gains != self.gains:
            self.abort_autotune("gains set by hand")
        self.gains = gains
        self.config = config
        self.sup.config = config
        if gains is not None:
            self.panel.clear(AlarmName.NO_VALID_GAINS, "gains set")

    def foreign_input(self, topic: str, reason: str, count: int) -> None:
        """A message on ``topic`` without the graph's tag (a copy, another graph's): not taken, alarmed until 10 s of
        own sim time pass without one."""
        self.panel.raise_(AlarmName.FOREIGN_INPUT, f"refused on {topic}: {reason[:160]}", Level.ERROR, topic=topic, count=count)
        self._foreign_at = self.now_ns / NS

    def _resynchronised(self, cause: str) -> None:
        self.panel.raise_(AlarmName.TIME_JUMP, cause, Level.WARN)
        self._resync_at = self.timeline.last / NS

    def _tick(self, now: float) -> None:
        self.sup.tick(now)
        if self._foreign_at is not None and now - self._foreign_at >= self.config.rejected_clear:
            self.panel.clear(AlarmName.FOREIGN_INPUT, f"no foreign input for {self.config.rejected_clear:g} s")
            self._foreign_at = None
        if self._resync_at is not None and now - self._resync_at >= self.config.rejected_clear:
            self.panel.clear(AlarmName.TIME_JUMP, f"gyro time steady for {self.config.rejected_clear:g} s")
            self._resync_at = None

    # ---- autotune --------------------------------------------------------------------------
    def start_autotune(self) -> Optional[str]:
        """Order an autotune about the course in force: None once it runs (or already ran), else why not."""
        if self.autotune is None:
            return "this vessel has no model the autotune can tune (the ore carrier's Nomoto model)"
        if self.autotune.active:
            return None
        if self.gains is None:
            return "no valid gains to start from"
        if self.track is not None:
            return "track mode: order a course first (the zigzag is sailed about a course in force)"
        if self.setpoint is None or self.heading is None:
            return "not engaged yet: no course in force"
        self.autotune.start(self.now_ns / NS, self.setpoint, self.gains)
        self._autotune_panel()
        return None

    def abort_autotune(self, why: str) -> None:
        """Stop a running autotune: the gains in force stay (the old ones, unless it has switched)."""
        if self.autotune is not None and self.autotune.active:
            self.autotune.abort(self.now_ns / NS, why)
            self._autotune_panel()

    def _autotune_order(self, now: float, heading: float, rate: float, rudder: float, reference: CourseReference) -> float:
        """The autotune's rudder order for this state; at the end of its switch, its gains become the core's."""

        def pd(gains: PDGains) -> float:  # this state's PD order with other gains (the reference as it stood)
            return autopilot_command(heading, rate, self.setpoint, reference, gains, self.limit, self.config.turn_rate, self.dt)[0]

        order = self.autotune.state(now, heading, rate, rudder, pd)
        if order.gains is not None:
            self.gains = order.gains
        self._autotune_panel()
        return order.command

    def _autotune_panel(self) -> None:
        """The autotune on ``/diagnostics``: WARN while it runs (announced at each new phase), OK with the outcome at its end."""
        status = self.autotune.status
        if (status.phase, status.version) == self._autotune_seen:
            return
        new_phase = status.phase != self._autotune_seen[0]
        self._autotune_seen = (status.phase, status.version)
        if self.autotune.active:
            self.panel.raise_(AlarmName.AUTOTUNE, status.detail, Level.WARN, announce=new_phase, phase=status.phase.value)
        elif status.result is not None:
            self.panel.clear(AlarmName.AUTOTUNE, status.detail)
