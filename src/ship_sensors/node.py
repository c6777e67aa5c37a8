"""The sensors node: the plant's true ``/ship/state`` in, what the ship's instruments give out (a run with sensors).

Plumbing around :class:`ship_sensors.readout.SensorsCore`. For each signed state it publishes:

- ``/sensors/measurements`` (``sensor_msgs/JointState``, signed like the graph's other links, one per
  state, stamped with the state's stamp): the channels with a new value and the actuators' angles,
  for the controllers. JointState because the graph's links are signed in ``JointState.effort``
  (:mod:`ship_msgs.auth`), and one message per state is what a lockstep controller answers; a
  channel without a new value is left out (the contract refuses non-finite values).
- the standard topics, for users and tools (unsigned: no node of the graph acts on them):
  ``/sensors/imu`` (``sensor_msgs/Imu``), ``/sensors/fix`` (``sensor_msgs/NavSatFix``, through the
  run's datum), ``/sensors/velocity_over_ground`` and ``/sensors/speed_log``
  (``geometry_msgs/TwistWithCovarianceStamped``), covariances from the suite's figures.

It reads ``/ship/state`` only once its measurements have their readers (the controllers that read
them and the recorder), so a lockstep plant, which waits for this node to read its state, starts
only when the whole chain listens. States without the run's tag are refused and alarmed
(``sensors/foreign_input``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from ship_base.alarms import AlarmName, AlarmPanel, Level, Throttle
from ship_base.geodesy import DEFAULT_DATUM, Datum
from ship_msgs import rosenv
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey
from ship_runtime.cpu import CpuMeter
from ship_runtime.process import node_main
from ship_sensors.readout import SensorsCore


class SensorsNode:
    """ROS wrapper around a :class:`SensorsCore`.

    Parameters
    ----------
    core : SensorsCore
    graph_id : str
    key : LinkKey
        The run's key: states must carry its tag; the measurements are signed with it.
    wait_for : sequence of str
        Nodes that must read ``/sensors/measurements`` before this node reads the state.
    datum : Datum
        Where the plant's north/east plane lies on the Earth (the fix's latitude and longitude).
    context : rclpy.Context, optional
    """

    def __init__(self, core: SensorsCore, graph_id: str, key: LinkKey, wait_for: Sequence[str] = (), datum: Datum = DEFAULT_DATUM,
                 context=None):
        from rclpy.clock import Clock, ClockType
        from rclpy.node import Node

        from ship_msgs import convert, navigation

        self.conv = convert
        self.navigation = navigation
        self.core = core
        self.key = key
        self.datum = datum
        self.frame = T.graph_frame(graph_id)
        self.node = Node(T.SENSORS, context=context)
        self.node.add_on_set_parameters_callback(rosenv.parameter_guard())
        self.log = self.node.get_logger()
        self.panel = AlarmPanel(T.SENSORS)
        self._throttle = Throttle()
        self.foreign = self.rejected = self.states = 0
        self.cpu = CpuMeter()
        pub = lambda topic: rosenv.publisher(self.node, topic)  # noqa: E731
        self.pub_measurements = pub(T.MEASUREMENTS)
        self.pub_imu, self.pub_fix, self.pub_velocity, self.pub_log = pub(T.IMU), pub(T.NAV_SAT_FIX), pub(T.GNSS_VELOCITY), pub(T.SPEED_LOG)
        self.pub_diag = pub(T.DIAGNOSTICS)
        self.wait_for = tuple(wait_for)
        self._state_sub = None
        self._listen_timer = self.node.create_timer(0.02, self._maybe_listen, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._maybe_listen()

    def _maybe_listen(self) -> None:
        if self._state_sub is None and rosenv.readers_present(self.pub_measurements, self.node, self.wait_for):
            self._state_sub = rosenv.subscribe(self.node, T.STATE, self._on_state, raw=True)
            self._listen_timer.cancel()

    def _on_state(self, data: bytes) -> None:
        self.cpu.tick()
        try:
            ns, _, joints = self.conv.parse_joint_state(data, required=("yaw", "north", "east"), key=self.key, topic=T.STATE.name)
        except self.conv.Unauthenticated as exc:  # not the plant's: nothing measured
            self.foreign += 1
            self.panel.raise_(AlarmName.FOREIGN_INPUT, f"refused on {T.STATE.name}: {str(exc)[:160]}", Level.ERROR, topic=T.STATE.name,
                              count=self.foreign)
            self._warn(f"refused state: {exc}")
            return
        except self.conv.InvalidMessage as exc:
            self.rejected += 1
            self._warn(f"rejected state: {exc}")
            return
        readout = self.core.state(ns, joints)
        if readout is None:
            return
        self.states += 1
        c = self.conv
        self.pub_measurements.publish(c.signed_joint_state(self.key, T.MEASUREMENTS.name, ns, self.frame, tuple(readout.channels),
                                                           tuple(readout.channels.values())))
        held, var = readout.held, self.core.variances
        attitude = [held.get(n) for n in ("heading", "roll", "roll_rate", "rate_of_turn")]
        if None not in attitude:  # from the first value of each (the sensors' latency at the start)
            self.pub_imu.publish(self.navigation.imu_bytes(ns, self.frame, *attitude, var))
        if readout.gnss_fresh:
            lat, lon = self.datum.to_geodetic(held["north"], held["east"])
            self.pub_fix.publish(self.navigation.nav_sat_fix_bytes(ns, self.frame, lat, lon, var["north"], var["east"]))
            self.pub_velocity.publish(self.navigation.velocity_over_ground_bytes(ns, self.frame, held["course_over_ground"], held["speed_over_ground"],
                                                                   var["course_over_ground"], var["speed_over_ground"]))
        if readout.log_fresh:
            self.pub_log.publish(self.navigation.speed_log_bytes(ns, self.frame, held["speed_through_water"], var["speed_through_water"]))
        due = self.panel.due(ns / 1e9)
        if due:
            self.pub_diag.publish(c.signed_diagnostics(self.key, ns, due, self.frame))

    def _warn(self, text: str) -> None:
        if self._throttle.ready():
            self.log.warning(text)

    def stats(self) -> dict:
        """What the node saw, for bringup's summary."""
        return {"states": self.states, "foreign_inputs": self.foreign, "rejected": self.rejected, "cpu": self.cpu.summary()}


def build_core(spec) -> SensorsCore:
    """The core of a run file's scenario: its sensor suite, seeded with the run's seed, on its vessel's control period."""
    from ship_sensors.suite import load_suite
    from ship_sim.vessel import vessel_info

    s = spec.scenario
    info = vessel_info(s.vessel, s.speed_kn)
    return SensorsCore(load_suite(s.sensors), info.sample_period, s.seed, info.speed, info.command_names)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m ship_sensors.node --run RUN.yaml``."""
    parser = argparse.ArgumentParser(prog="ship_sensors.node", description="The ship's instruments on the graph (a run with sensors).")
    parser.add_argument("--run", required=True, help="run file written by bringup (scenario, sensors, graph identity)")
    parser.add_argument("--wait-for", nargs="*", default=None, help="nodes that must read /sensors/measurements before this node reads "
                        "the state (default: the run's controllers that read it, and the recorder)")
    parser.add_argument("--stats", type=Path, help="write what the node saw as JSON here at exit")
    args, ros_args = parser.parse_known_args(argv)

    def prepare(key: LinkKey):
        from ship_sim.scenario import load_run

        spec = load_run(args.run)
        core = build_core(spec)
        wait_for = args.wait_for
        if wait_for is None:
            wait_for = [c for c in spec.scenario.controllers if c in T.MEASUREMENTS.subscribers] + [T.RECORDER]
        return lambda: SensorsNode(core, spec.graph_id, key, wait_for)

    return node_main(T.SENSORS, prepare, ros_args, stats=args.stats)


if __name__ == "__main__":
    sys.exit(main())
