"""The plant node: integrates the vessel, publishes ``/clock`` and the ship's state, takes commands.

Two ways to run:

- **lockstep** (scenarios): the plant publishes the state of step k, waits until every expected
  controller has answered with a command stamped with that state's stamp, then integrates one
  control period. Results do not depend on CPU speed. A controller that does not answer within
  ``answer_timeout`` wall seconds is reported and its last command held.
- **live**: a wall timer steps the plant at ``rtf`` times real time with the latest commands.

Scenario setpoints are published here (the simulated officer) on ``/bridge/course_setpoint``;
in lockstep the plant waits for the autopilot to acknowledge the new course on
``/autopilot/set_course`` before publishing the state, so the change is applied on the same step
in every run.

Commands: each command topic is a JointState naming actuators; contributions to the same actuator
from several controllers add up (the vessel clips the sum to its limits).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ship_bridge import rosenv
from ship_bridge.alarms import AlarmName, AlarmPanel, Level, Throttle
from ship_bridge.config import ConfigError
from ship_bridge.course_keeper import NS, CourseKeeper, same_angle
from ship_bridge.scenario import Scenario, SetpointEvent, load_scenario
from ship_msgs import topics as T
from ship_sim.vessel import Vessel, VesselContext, load_vessel

COMMAND_MAX_AGE = 10.0  # s of sim time a live command may be old (publish manual ones with a current stamp)
COMMAND_MAX_LEAD = 1.0  # s of sim time a command's stamp may be ahead (no controller answers the future)
HUMAN_PERIOD_NS = NS  # /bridge/heading, /bridge/rudder_angle, /bridge/roll_angle: once per sim second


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
        Roles whose commands the plant waits for in lockstep.
    setpoints : tuple of SetpointEvent
    initial_heading : float
        [rad]
    subscribers : int
        Subscribers ``/ship/state`` must have before the first step (controllers + recorder).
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
    """

    lockstep: bool = True
    duration: Optional[float] = None
    rtf: float = 1.0
    controllers: tuple[str, ...] = (T.AUTOPILOT,)
    setpoints: tuple[SetpointEvent, ...] = ()
    initial_heading: float = 0.0
    subscribers: int = 0
    answer_timeout: float = 6.0
    start_timeout: float = 30.0
    settle: float = 0.5
    command_hold: float = 5.0
    lost_after: int = 2


@dataclass
class PlantStats:
    """What happened during the run, for the summary."""

    steps: int = 0
    timeouts: dict[str, int] = field(default_factory=dict)
    rejected: int = 0
    wall_start: float = 0.0
    wall_end: float = 0.0


class PlantNode:
    """ROS wrapper around a :class:`Vessel`: messages in, ``vessel.step``, messages out.

    Parameters
    ----------
    vessel : Vessel
    run : PlantRun
    context : rclpy.Context, optional
        A private context (tests); the default context otherwise.
    """

    def __init__(self, vessel: Vessel, run: PlantRun, context=None):
        from rclpy.node import Node

        from ship_msgs import convert

        self.conv = convert
        self.vessel = vessel
        self.run = run
        self.node = Node("plant", context=context)
        self.log = self.node.get_logger()
        self.dt_ns = int(round(vessel.sample_period * NS))
        self._command_bounds = {n: math.pi / 2 for n in vessel.command_names}  # plausibility bound of any command [rad]
        self.k = 0
        self.x = vessel.initial_state(run.initial_heading)
        self.contrib: dict[str, dict[str, float]] = {role: {} for role in T.COMMAND_TOPICS}
        self.pending: set[str] = set()
        self.deadline = math.inf
        self.awaiting_ack: Optional[float] = None
        self.next_event = 0
        self.started = False
        self.published = False  # live mode: the state at t = 0 is out
        self.done = False
        self.stats = PlantStats(timeouts={c: 0 for c in run.controllers})
        self._log_throttle = Throttle()
        self.panel = AlarmPanel("plant")
        self.lost: set[str] = set()  # controllers the lockstep no longer waits for
        self.missed = {c: 0 for c in run.controllers}
        self.last_command_ns = {role: 0 for role in T.COMMAND_TOPICS}
        self.console = CourseKeeper()  # the course in force, re-sent to an autopilot that lost it

        pub = lambda topic: self.node.create_publisher(topic.msg_class, topic.name, topic.qos.to_rclpy())  # noqa: E731
        self.pub_clock = pub(T.CLOCK)
        self.pub_state = pub(T.STATE)
        self.pub_heading = pub(T.HEADING_DEG)
        self.pub_rudder = pub(T.RUDDER_DEG)
        names = vessel.joint_names
        self.i_yaw = names.index("yaw")
        self.i_steer = names.index(vessel.steering_joint)
        self.i_roll = names.index("roll") if "roll" in names else None  # roll only where the vessel models it
        self.pub_roll = pub(T.ROLL_DEG) if self.i_roll is not None else None
        self.pub_wave = pub(T.WAVE_ELEVATION) if hasattr(vessel, "wave_elevation") else None
        self.pub_setpoint = pub(T.COURSE_SETPOINT)
        self.pub_diag = pub(T.DIAGNOSTICS)
        for role, topic in T.COMMAND_TOPICS.items():
            self.node.create_subscription(topic.msg_class, topic.name, lambda msg, r=role: self._on_command(r, msg), topic.qos.subscriber())
        self.node.create_subscription(T.SET_COURSE.msg_class, T.SET_COURSE.name, self._on_set_course, T.SET_COURSE.qos.subscriber())
        self.node.create_subscription(T.COURSE_SETPOINT.msg_class, T.COURSE_SETPOINT.name, self._on_setpoint, T.COURSE_SETPOINT.qos.subscriber())
        self.wall_start_wait = time.monotonic()
        self._connected_at: Optional[float] = None
        self._timer = self.node.create_timer(0.02, self._poll)  # wall clock: connection wait + watchdog
        self._live_timer = None

    # ---- time and schedule -------------------------------------------------------------
    @property
    def t_ns(self) -> int:
        return self.k * self.dt_ns

    @property
    def t(self) -> float:
        return self.t_ns / NS

    def _at_end(self) -> bool:
        """True once the state at t = duration has been published: nothing more to integrate."""
        return self.run.duration is not None and self.t_ns >= int(round(self.run.duration * NS))

    # ---- connection and watchdog ---------------------------------------------------------
    def _connected(self) -> bool:
        """Enough readers of /ship/state, and among them every controller of the run.

        The count alone is not enough: any outside reader (a ``ros2 topic echo``, a test's
        watcher) would stand in for a controller that is not listening yet.
        """
        if self.pub_state.get_subscription_count() < self.run.subscribers:
            return False
        listening = {info.node_name for info in self.node.get_subscriptions_info_by_topic(T.STATE.name)}
        return set(self.run.controllers) <= listening

    def _poll(self) -> None:
        now = time.monotonic()
        if not self.started:
            if self._connected() and self._connected_at is None:
                self._connected_at = now
            if self._connected_at is not None and now - self._connected_at >= self.run.settle:
                self.started = True
                self.stats.wall_start = now
                self.log.info(f"graph connected; starting {'lockstep' if self.run.lockstep else 'live'} run of {self.vessel.name}")
                if self.run.lockstep:
                    self._begin_step()
                else:
                    self._live_timer = self.node.create_timer(self.vessel.sample_period / self.run.rtf, self._live_tick)
            elif now - self.wall_start_wait > self.run.start_timeout:
                self.log.error(f"/ship/state has {self.pub_state.get_subscription_count()} subscribers after {self.run.start_timeout:.0f} s; expected {self.run.subscribers}")
                self.done = True
            return
        if self.run.lockstep and now > self.deadline:
            if self.awaiting_ack is not None:
                self.log.warning(f"no acknowledgement of the course setpoint within {self.run.answer_timeout:g} s at t={self.t:.2f} s; going on")
                self.awaiting_ack = None
                self._publish_state()
            elif self.pending:
                for role in sorted(self.pending):
                    self.stats.timeouts[role] += 1
                    self.missed[role] += 1
                    self.log.warning(f"{role} did not answer step {self.k} (t={self.t:.2f} s) within {self.run.answer_timeout:g} s; holding its last command")
                    if self.missed[role] >= self.run.lost_after:
                        self.lost.add(role)
                        self.panel.raise_(AlarmName.CONTROLLER_LOST, f"{role} silent for {self.missed[role]} steps: no longer waited for",
                                          Level.ERROR, controller=role)
                        self.log.error(f"{role} lost: running on without it until it answers again")
                self.pending.clear()
                self._advance()

    # ---- lockstep ------------------------------------------------------------------------
    def _due_events(self) -> list[SetpointEvent]:
        due = []
        while self.next_event < len(self.run.setpoints) and int(round(self.run.setpoints[self.next_event].time * NS)) <= self.t_ns:
            due.append(self.run.setpoints[self.next_event])
            self.next_event += 1
        return due

    def _begin_step(self) -> None:
        due = self._due_events()
        for event in due:
            self._order(event.course)
        if due and self.run.lockstep and T.AUTOPILOT in self.run.controllers and T.AUTOPILOT not in self.lost:
            course = due[-1].course % (2 * math.pi)
            if not same_angle(self.console.acked, course):  # the autopilot announces a course only when it changes
                self.awaiting_ack = course
                self.deadline = time.monotonic() + self.run.answer_timeout
                return
        self._publish_state()

    def _order(self, course: float) -> None:
        """The simulated officer orders a course: it is in force from now (not when our own message comes back)."""
        self.console.order(course)
        self.pub_setpoint.publish(self.conv.course_setpoint(math.degrees(course)))

    def _on_setpoint(self, msg) -> None:
        """Track the course in force; invalid values are the autopilot's to reject and alarm."""
        try:
            self.console.order(self.conv.read_course_setpoint(msg))
        except self.conv.InvalidMessage:
            pass

    def _on_set_course(self, msg) -> None:
        self.console.announce(self.conv.read_degrees(msg))
        if self.awaiting_ack is not None and same_angle(self.console.acked, self.awaiting_ack):
            self.awaiting_ack = None
            self._publish_state()

    def _watch_commands(self) -> None:
        """Sim-time watchdog: a controller silent for ``command_hold`` goes back to neutral."""
        for role, last in self.last_command_ns.items():
            if role in self.run.controllers and self.contrib[role] and self.t_ns - last > int(self.run.command_hold * NS):
                self.contrib[role] = {}
                self.panel.raise_(AlarmName.COMMAND_TIMEOUT, f"no command from {role} for {self.run.command_hold:g} s: its actuators to neutral",
                                  Level.ERROR, controller=role)
        # The console keeps the course in force and sends it again to an autopilot that lost it
        # (ship_bridge.course_keeper); in lockstep not while a new course awaits its acknowledgement.
        if self.run.lockstep and self.awaiting_ack is not None:
            return
        silent = T.AUTOPILOT in self.run.controllers and self.t_ns - self.last_command_ns[T.AUTOPILOT] > self.console.silent_period
        course = self.console.resend(self.t_ns, silent)
        if course is not None:
            self.pub_setpoint.publish(self.conv.course_setpoint(math.degrees(course)))

    def _publish_state(self) -> None:
        position, velocity = self.vessel.joint_state(self.t, self.x)
        position = np.array(position, dtype=float)
        position[self.i_yaw] %= 2 * math.pi  # published heading is compass-wrapped; the model keeps it unwrapped
        # the state first: the controllers start on it while the plant publishes the rest (log times are stamps)
        self.pub_state.publish(self.conv.joint_state(self.t_ns, self.vessel.joint_names, position, velocity))
        self.pub_clock.publish(self.conv.clock(self.t_ns))
        if self.pub_wave is not None:
            self.pub_wave.publish(self.conv.scalar(self.vessel.wave_elevation(self.t)))
        if self.t_ns % HUMAN_PERIOD_NS == 0:  # the human edge at 1 Hz of sim time: a repeater display, not a data channel
            self.pub_heading.publish(self.conv.degrees(position[self.i_yaw], wrap=True))
            self.pub_rudder.publish(self.conv.degrees(position[self.i_steer]))
            if self.pub_roll is not None:
                self.pub_roll.publish(self.conv.degrees(position[self.i_roll]))
        self._watch_commands()
        due = self.panel.due(self.t)
        if due:
            self.pub_diag.publish(self.conv.diagnostics(self.t_ns, due))
        if self.run.lockstep:
            self.pending = set(self.run.controllers) - self.lost
            self.deadline = time.monotonic() + self.run.answer_timeout
            if not self.pending:
                self._advance()

    def _advance(self) -> None:
        if self._at_end():
            self._finish()
            return
        self._integrate()
        self._begin_step()

    def _integrate(self) -> None:
        self.x = self.vessel.step(self.t, self.x, self._command_vector())
        self.k += 1
        self.stats.steps += 1

    def _finish(self) -> None:
        if not self.done:
            self.done = True
            self.stats.wall_end = time.monotonic()
            self.log.info(f"run complete: {self.stats.steps} steps to t={self.t:.1f} s")

    # ---- live ----------------------------------------------------------------------------
    def _live_tick(self) -> None:
        if self.done:
            return
        if self.published:
            if self._at_end():
                self._finish()
                return
            self._integrate()
        self.published = True
        for event in self._due_events():
            self._order(event.course)
        self._publish_state()

    # ---- commands ------------------------------------------------------------------------
    def _command_vector(self) -> np.ndarray:
        return np.array([sum(c.get(name, 0.0) for c in self.contrib.values()) for name in self.vessel.command_names])

    def _on_command(self, role: str, msg) -> None:
        try:
            ns, command = self.conv.read_command(msg, self.vessel.command_names, self._command_bounds)
            # no answer comes from the future; live mode also refuses commands older than COMMAND_MAX_AGE
            self.conv.check_stamp(ns, self.t_ns, max_past=math.inf if self.run.lockstep else COMMAND_MAX_AGE, max_future=COMMAND_MAX_LEAD)
        except self.conv.InvalidMessage as exc:
            self.stats.rejected += 1
            self.panel.raise_(AlarmName.REJECTED_INPUT, f"rejected command from {role}: {exc}", Level.WARN, count=self.stats.rejected)
            if self._log_throttle.ready():
                self.log.warning(f"rejected command from {role}: {exc}; keeping the last good one")
            return
        current = ns == self.t_ns
        if self.run.lockstep and self.started and not current and role not in self.lost:
            return  # an answer to another step (late or early): not this step's command
        self.contrib[role] = command
        self.last_command_ns[role] = self.t_ns
        self.missed[role] = 0
        self.panel.clear(AlarmName.COMMAND_TIMEOUT, f"{role} commanding again")
        if role in self.lost and (current or not self.run.lockstep):
            self.lost.discard(role)
            self.panel.clear(AlarmName.CONTROLLER_LOST, f"{role} back")
            self.log.info(f"{role} answers again at t={self.t:.2f} s")
        if self.run.lockstep and role in self.pending:
            self.pending.discard(role)
            if not self.pending:
                self._advance()

    def summary(self) -> dict:
        """Run statistics for bringup's summary."""
        wall = (self.stats.wall_end or time.monotonic()) - (self.stats.wall_start or time.monotonic())
        return {
            "vessel": self.vessel.name,
            "mode": "lockstep" if self.run.lockstep else "live",
            "steps": self.stats.steps,
            "sim_time_s": self.t,
            "wall_time_s": wall,
            "real_time_factor": self.t / wall if wall > 0 else None,
            "controller_timeouts": self.stats.timeouts,
            "rejected_commands": self.stats.rejected,
            "alarms_raised": dict(self.panel.raised_count),
            "controllers_lost_at_end": sorted(self.lost),
        }


def plant_run_from_scenario(scenario: Scenario, lockstep: bool, rtf: float, subscribers: int) -> PlantRun:
    """The plant's part of a scenario."""
    return PlantRun(
        lockstep=lockstep,
        duration=scenario.duration,
        rtf=rtf,
        controllers=tuple(scenario.controllers),
        setpoints=scenario.setpoints,
        initial_heading=scenario.initial_heading,
        subscribers=subscribers,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m ship_sim.node``."""
    parser = argparse.ArgumentParser(prog="ship_sim.node", description="The plant node (vessel dynamics, /clock, /ship/state).")
    parser.add_argument("--scenario", help="scenario name or path (lockstep unless --live)")
    parser.add_argument("--vessel", default="ore_carrier", help="vessel without a scenario (live mode)")
    parser.add_argument("--seed", type=int, help="override the scenario's seed")
    parser.add_argument("--live", action="store_true", help="run in wall-clock time even with a scenario")
    parser.add_argument("--rtf", type=float, default=1.0, help="real-time factor in live mode (default 1)")
    parser.add_argument("--subscribers", type=int, default=0, help="subscribers /ship/state must have before starting")
    parser.add_argument("--answer-timeout", type=float, default=6.0, help="wall s to wait for a controller (lockstep, default 6)")
    parser.add_argument("--summary", type=Path, help="write run statistics as JSON here at exit")
    args, ros_args = parser.parse_known_args(argv)

    rosenv.configure()
    try:
        if args.scenario:
            scenario = load_scenario(args.scenario, seed=args.seed)
            vessel = load_vessel(scenario.vessel, scenario.vessel_context())
            run = plant_run_from_scenario(scenario, not args.live, args.rtf, args.subscribers)
        else:
            vessel = load_vessel(args.vessel, VesselContext(seed=args.seed or 0))
            run = PlantRun(lockstep=False, rtf=args.rtf, subscribers=args.subscribers)
        if not args.rtf > 0:
            raise ConfigError(f"--rtf: expected a positive real-time factor, found {args.rtf}")
        from dataclasses import replace

        run = replace(run, answer_timeout=args.answer_timeout)
    except ConfigError as exc:
        print(f"plant: {exc}", file=sys.stderr)
        return 2

    plant = rosenv.run_node(lambda: PlantNode(vessel, run), ros_args, done_attr="done")
    if plant is not None and args.summary:
        args.summary.write_text(json.dumps(plant.summary(), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
