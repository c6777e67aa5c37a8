"""The autopilot node: gyro state and course setpoint in, PD rudder command (paper 1, eq. 4) out.

Driven by ``/ship/state`` messages (one command per state, stamped with the state's stamp), not by
sim-time timers, which skip ticks above real time on these machines. Until a setpoint arrives the
autopilot holds the heading it first sees, as a commercial autopilot does when engaged. A bad
setpoint (NaN, inf, absurd) is logged and ignored; the last good course stays in force.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Optional, Sequence

from ship_autopilot.pd import CourseReference, PDGains, autopilot_command, load_gains
from ship_autopilot.supervision import AutopilotConfig, Supervisor
from ship_bridge import rosenv
from ship_bridge.alarms import AlarmName, Level, Throttle
from ship_bridge.config import ConfigError, load_file, resolve, wrap_to_pi
from ship_msgs import topics as T

ENGAGE_WAIT = 1.0  # wall s a graph-started autopilot waits for the course in force before engaging (default)


class AutopilotNode:
    """ROS wrapper around :func:`autopilot_command` (eq. 4, optionally on a rate-of-turn reference) and the :class:`Supervisor`.

    Parameters
    ----------
    gains : PDGains or None
        None: no valid gains; the autopilot commands midships and raises ``no_valid_gains``.
    steering_joint : str
        Actuator name in the command (``rudder``; ``pod`` on the cruise ship).
    steering_limit : float
        Command limit [rad].
    config : AutopilotConfig
        Course reference, alarm limits and the gyro watchdog.
    sample_period : float
        Control period [s] (the reference model advances by it on each state).
    wait_subscribers : int
        Subscribers the command topic must have before the autopilot listens to the state, so its
        first answer reaches the plant and the recorder (0: listen at once).
    engage_wait : float
        Wall seconds to wait, once connected, for the course in force before engaging on the
        present heading (a restarted autopilot waits long: the plant re-sends the course while
        the autopilot is silent).
    context : rclpy.Context, optional
    """

    def __init__(self, gains: Optional[PDGains], steering_joint: str, steering_limit: float,
                 config: AutopilotConfig = AutopilotConfig(), sample_period: float = 0.1, wait_subscribers: int = 0,
                 engage_wait: float = ENGAGE_WAIT, context=None):
        from rclpy.clock import Clock, ClockType
        from rclpy.node import Node
        from rclpy.parameter import Parameter

        from ship_msgs import convert

        self.conv = convert
        self.gains = gains
        self.joint = steering_joint
        self.limit = steering_limit
        self.node = Node("autopilot", context=context, parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.log = self.node.get_logger()
        self.config = config
        self.dt = sample_period
        self.sup = Supervisor(config)
        self.reference: Optional[CourseReference] = None
        self.setpoint: Optional[float] = None
        self.last_command = 0.0
        self.now_ns = 0
        self._heading: Optional[float] = None  # last valid gyro heading [rad]
        self.last_state_ns: Optional[int] = None  # stamp of the last valid state
        self._log_throttle = Throttle()
        if gains is None:
            self.sup.panel.raise_(AlarmName.NO_VALID_GAINS, "no valid gains: rudder held midships", Level.ERROR)
        pub = lambda t: self.node.create_publisher(t.msg_class, t.name, t.qos.to_rclpy())  # noqa: E731
        self.pub_command = pub(T.RUDDER_COMMAND)
        self.pub_set_course = pub(T.SET_COURSE)
        self.pub_diag = pub(T.DIAGNOSTICS)
        self.node.create_subscription(T.COURSE_SETPOINT.msg_class, T.COURSE_SETPOINT.name, self._on_setpoint, T.COURSE_SETPOINT.qos.subscriber())
        self.wait_subscribers = wait_subscribers
        self.engage_wait = engage_wait
        self._state_sub = None
        self._matched_at: Optional[float] = None
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._listen_timer = self.node.create_timer(0.02, self._maybe_listen, clock=wall)
        self._watchdog = self.node.create_timer(0.2, self._watch_gyro, clock=wall)
        self._maybe_listen()

    @property
    def rejected(self) -> int:
        return self.sup.rejected

    def _maybe_listen(self) -> None:
        """Listen to the state once the command reaches its readers and a course is known (or 1 s has passed).

        The wait lets a restarted autopilot receive the course in force (the plant re-announces it
        to a new reader) instead of engaging on whatever heading the ship has.
        """
        if self._state_sub is not None or self.pub_command.get_subscription_count() < self.wait_subscribers:
            return
        if self._matched_at is None:
            self._matched_at = time.monotonic()
        if self.setpoint is None and self.wait_subscribers and time.monotonic() - self._matched_at < self.engage_wait:
            return
        self._state_sub = self.node.create_subscription(T.STATE.msg_class, T.STATE.name, self._on_state, T.STATE.qos.subscriber())
        self._listen_timer.cancel()

    def _publish_alarms(self) -> None:
        due = self.sup.panel.due(self.now_ns * 1e-9)
        if due:
            self.pub_diag.publish(self.conv.diagnostics(self.now_ns, due))

    def _reject(self, what: str, exc: Exception) -> None:
        self.sup.on_rejected(self.now_ns * 1e-9, what, str(exc))
        if self._log_throttle.ready():
            self.log.warning(f"rejected {what}: {exc}; keeping the last good value ({self.rejected} rejected so far)")
        self._publish_alarms()

    def _set_course(self, course: float, heading: Optional[float] = None) -> None:
        changed = self.setpoint is None or abs(course - self.setpoint) > 1e-12
        self.setpoint = course
        if heading is not None:
            self.sup.on_setpoint(float(wrap_to_pi(heading - course)))
        if changed:  # a flood of one value is announced once
            self.pub_set_course.publish(self.conv.degrees(course, wrap=True))

    def _on_setpoint(self, msg) -> None:
        try:
            course = self.conv.read_course_setpoint(msg)
        except self.conv.InvalidMessage as exc:
            self._reject("course setpoint", exc)
            return
        self._set_course(course, self._heading)

    def _on_state(self, msg) -> None:
        ns = self.conv.stamp_ns(msg.header.stamp)
        now = ns * 1e-9
        try:
            if self.last_state_ns is not None:  # the gyro's time only goes forward, by at most a minute
                self.conv.check_stamp(ns, self.last_state_ns, max_past=0.0, max_future=60.0)
            _, joints = self.conv.read_joint_state(msg, required=("yaw",))
            heading, rate = joints["yaw"]
            if math.isnan(rate):
                raise self.conv.InvalidMessage("yaw joint carries no velocity (yaw rate)")
        except self.conv.InvalidMessage as exc:
            self._reject("gyro state", exc)
            # answer anyway (lockstep waits for it): hold the last command, midships once the gyro is stale
            command = 0.0 if self.sup.gyro_stale(now) else self.last_command
            self.pub_command.publish(self.conv.joint_state(ns, [self.joint], [command]))
            self._publish_alarms()
            return
        self._heading = heading
        self.last_state_ns = ns
        self.now_ns = max(self.now_ns, ns)
        if self.setpoint is None:
            self._set_course(heading % (2 * math.pi), heading)  # engage on the present heading
        self.sup.on_valid_state(now, float(wrap_to_pi(heading - self.setpoint)))
        if self.reference is None:
            self.reference = CourseReference(heading)
        if self.gains is None:
            command = 0.0
        else:
            command, self.reference = autopilot_command(heading, rate, self.setpoint, self.reference, self.gains, self.limit,
                                                        self.config.turn_rate, self.dt)
        self.last_command = command
        self.pub_command.publish(self.conv.joint_state(ns, [self.joint], [command]))
        self.sup.tick(now)
        self._publish_alarms()

    def _watch_gyro(self) -> None:
        """Sim clock running but no gyro state: alarm and midships (live mode takes any stamp)."""
        ns = self.node.get_clock().now().nanoseconds
        if ns <= self.now_ns or self.sup.last_valid_state is None:
            return
        if self.sup.gyro_stale(ns * 1e-9):
            self.now_ns = ns
            self.last_command = 0.0
            self.pub_command.publish(self.conv.joint_state(ns, [self.joint], [0.0]))
            self._publish_alarms()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m ship_autopilot.node``."""
    parser = argparse.ArgumentParser(prog="ship_autopilot.node", description="PD heading autopilot (paper 1, eq. 4).")
    parser.add_argument("--vessel", default="ore_carrier", help="vessel whose steering actuator and limit to use")
    parser.add_argument("--speed-kn", type=float, help="vessel speed [kn] where the model is speed dependent")
    parser.add_argument("--gains", default="default", help="gains name in config/gains or a path")
    parser.add_argument("--config", default="default", help="course reference and alarm settings in config/autopilot (default: default)")
    parser.add_argument("--wait-subscribers", type=int, default=0, help="subscribers the command topic needs before listening")
    parser.add_argument("--engage-wait", type=float, default=ENGAGE_WAIT, help="wall s to wait for the course in force before engaging on the heading")
    args, ros_args = parser.parse_known_args(argv)

    rosenv.configure()
    try:
        from ship_sim.vessel import VesselContext, load_vessel

        vessel = load_vessel(args.vessel, VesselContext(speed_kn=args.speed_kn))
        config = load_file(AutopilotConfig, resolve(args.config, "autopilot"))
    except ConfigError as exc:
        print(f"autopilot: {exc}", file=sys.stderr)
        return 2
    try:
        gains: Optional[PDGains] = load_gains(args.gains)
    except ConfigError as exc:  # run, but hold midships and raise the alarm: the bridge must see it
        print(f"autopilot: {exc}; no valid gains, rudder held midships", file=sys.stderr)
        gains = None

    def make() -> AutopilotNode:
        ap = AutopilotNode(gains, vessel.steering_joint, vessel.steering_limit, config, vessel.sample_period, args.wait_subscribers,
                           args.engage_wait)
        if gains is not None:
            ap.log.info(f"gains kp={gains.kp:g} kd={gains.kd:g} s; steering {vessel.steering_joint} limit {math.degrees(vessel.steering_limit):g} deg")
        return ap

    rosenv.run_node(make, ros_args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
