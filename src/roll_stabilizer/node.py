"""The stabilizer node: ship state in, fin and pod commands (LQR or FW-LQR, paper 2) out.

The gain is designed at start-up from the run's stabilizer design (``config/stabilizer``) on the
vessel's linear model (nominal plant by eq. 27 unless the file fixes the frequency). Plumbing
around :class:`roll_stabilizer.core.StabilizerCore`: one signed command answers each signed
``/ship/state`` (:mod:`ship_msgs.auth`), stamped with its stamp; a state without the run's tag is not
answered (``foreign_input``). How the pods are shared with the autopilot:
:mod:`roll_stabilizer.sharing`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Callable, Optional, Sequence

import numpy as np

from roll_stabilizer.config import FwLqrConfig, RollWeightConfig, StabilizerConfig, load_stabilizer_config
from roll_stabilizer.controller import FwLqrController
from roll_stabilizer.core import REQUIRED, StabilizerCore
from roll_stabilizer.sharing import PodShareModel
from ship_base.alarms import AlarmName, Level, Throttle
from ship_base.config import ConfigError, read_yaml, resolve
from ship_base.units import NS
from ship_msgs import params, rosenv
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey

ACTUATORS = ("fin", "pod")


class StabilizerNode:
    """ROS wrapper around a :class:`StabilizerCore`.

    Parameters
    ----------
    core : StabilizerCore
    graph_id : str
        This graph's name (the frame_id prefix).
    key : LinkKey
        The run's key: states must carry its tag; commands are signed with it.
    wait_for : sequence of str
        Nodes that must subscribe to the command topic before the node listens to the state.
    controllers : sequence of str
        The run's controllers (who may publish the command topics; others are alarmed).
    design : dict, optional
        The design file's raw mapping: its settings become ROS parameters (:data:`PARAMS`).
    redesign : callable, optional
        ``StabilizerConfig -> (controller or None, message)``, run in a background thread on a change
        of design parameters; the new gain goes into service at the next state, no step missed.
    context : rclpy.Context, optional
    """

    def __init__(self, core: StabilizerCore, graph_id: str, key: LinkKey, wait_for: Sequence[str] = (), controllers: Sequence[str] = (T.STABILIZER,),
                 design: Optional[dict] = None, redesign: Optional[Callable] = None, context=None):
        from rclpy.clock import Clock, ClockType
        from rclpy.node import Node

        from ship_msgs import convert

        self.conv = convert
        self.core = core
        self.key = key
        self.frame = T.graph_frame(graph_id)
        self.node = Node(T.STABILIZER, context=context)
        self.log = self.node.get_logger()
        self._throttle = Throttle()
        self.foreign = 0
        self.cpu = rosenv.CpuMeter()
        self.pub_command = rosenv.publisher(self.node, T.STABILIZER_COMMAND)
        self.pub_diag = rosenv.publisher(self.node, T.DIAGNOSTICS)
        self.watch = rosenv.GraphWatch(self.node, self.core.panel, controllers)
        self._redesign = redesign
        self._designed: Optional[tuple] = None  # (controller, message) from the background design, not yet in service
        self.redesigns = 0
        self.params: Optional[params.ParamSet] = None
        if design is None:
            self.node.add_on_set_parameters_callback(rosenv.parameter_guard())
        else:
            self._design_config = build_design(design)[1]
            self.params = params.ParamSet(PARAMS, {**design, "enabled": True}, build_design, self._reconfigure, clock=lambda: self.core.now_ns / NS)
            self._starting = True  # a parameters file's design is made before the first state
            params.declare(self.node, self.params)
            self._starting = False
            params.declare_info(self.node, "graph_id", graph_id, "this graph's identity (frame_id prefix)")
        self.wait_for = tuple(wait_for)
        self._state_sub = None
        self._timer = self.node.create_timer(0.02, self._maybe_listen, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._maybe_listen()

    @property
    def panel(self):
        return self.core.panel

    def _maybe_listen(self) -> None:
        if self._state_sub is None and rosenv.readers_present(self.pub_command, self.node, self.wait_for):
            self._state_sub = rosenv.subscribe(self.node, T.STATE, self._on_state, raw=True)
            self._timer.cancel()

    def _answer(self, ns: int, u: np.ndarray) -> None:
        self.pub_command.publish(self.conv.signed_joint_state(self.key, T.STABILIZER_COMMAND.name, ns, self.frame, ACTUATORS, u))
        due = self.core.panel.due(self.core.now_ns * 1e-9)
        if due:
            self.pub_diag.publish(self.conv.signed_diagnostics(self.key, self.core.now_ns, due, self.frame))

    def _reconfigure(self, enabled_and_config) -> None:
        """A parameter change: switched on or off at once; a new design computed in the background (no state waits for it).

        A parameters file read while the node starts is designed at once: the first state meets the file's design.
        """
        import threading

        enabled, cfg = enabled_and_config
        self.core.enabled = enabled
        if cfg == self._design_config or self._redesign is None:
            return
        self._design_config = cfg

        def design() -> None:
            self._designed = self._redesign(cfg)

        if self._starting:
            design()
            self._switch_if_designed()
        else:
            threading.Thread(target=design, name="redesign", daemon=True).start()

    def _switch_if_designed(self) -> None:
        designed, self._designed = self._designed, None
        if designed is None:
            return
        controller, message = designed
        if controller is None:
            self.core.panel.raise_(AlarmName.DESIGN_FAILED, message, Level.WARN)
            self.log.error(f"redesign refused, the gain in service stays: {message}")
            return
        self.core.panel.clear(AlarmName.DESIGN_FAILED, "designed")
        self.core.switch(controller)
        self.redesigns += 1
        self.log.info(f"redesigned: {message}")

    def _on_state(self, data: bytes) -> None:
        self.cpu.tick()
        if self._designed is not None:
            self._switch_if_designed()
        try:
            ns, _, joints = self.conv.parse_joint_state(data, required=REQUIRED, key=self.key, topic=T.STATE.name)
        except self.conv.Unauthenticated as exc:  # not the plant's: not answered
            self.foreign += 1
            self.core.panel.raise_(AlarmName.FOREIGN_INPUT, f"refused on {T.STATE.name}: {str(exc)[:160]}", Level.ERROR,
                                   topic=T.STATE.name, count=self.foreign)
            if self._throttle.ready():
                self.log.warning(f"refused state: {exc}")
            return
        except self.conv.InvalidMessage as exc:  # the plant's, signed, but not what the stabilizer needs: fins and pods to zero
            sec, nanosec, _ = self.conv.cdr.header(data)
            ns = sec * NS + nanosec
            if self._throttle.ready():
                self.log.warning(f"rejected state: {exc}; fins and pods to zero")
            self._answer(ns, self.core.invalid_state(ns, str(exc)))
            return
        u = self.core.state(ns, joints)
        if u is not None:
            self._answer(ns, u)


    def stats(self) -> dict:
        """What the stabilizer saw, for bringup's summary."""
        return {"rejected": self.core.rejected, "foreign_inputs": self.foreign, "alarms_raised": dict(self.core.panel.raised_count),
                "redesigns": self.redesigns, "parameters": self.params.values() if self.params else None,
                "parameter_changes": self.params.changes if self.params else [], "cpu": self.cpu.summary()}


#: The stabilizer's run-time parameters: ``enabled`` and the keys of its design file.
PARAMS = (
    params.Param("enabled", "stabilizer on (true) or off (false: fins and pods at zero)", kind=bool),
    params.Param("method", "design method: lqr (eqs. 20-23) or fwlqr (eqs. 28-43); a change is designed in the background", kind=str),
    params.Param("actuators", "actuators the design uses: [fin], [pod] or [fin, pod]", kind=list),
    params.Param("fwlqr.rho", "FW-LQR input weight rho (eq. 30)", within=FwLqrConfig),
    params.Param("fwlqr.roll_weight.peak_frequency_rad_s", "frequency of the peak of the roll weight w11 [rad/s]", within=RollWeightConfig),
    params.Param("fwlqr.roll_weight.peak_gain", "|w11| at its peak", within=RollWeightConfig),
    params.Param("switch_on_time_s", "sim time the stabilizer starts commanding [s]", read_only=True, within=StabilizerConfig),
    params.Param("fin_limit_deg", "fin command saturation [deg]", read_only=True, within=StabilizerConfig),
    params.Param("pod_limit_deg", "the stabilizer's pod share saturation [deg]", read_only=True, within=StabilizerConfig),
)

#: What the stabilizer only reports (read-only, declared by :meth:`StabilizerNode.__init__`; a parameters file's are ignored).
INFO_PARAMS = ("graph_id",)


def build_design(mapping: dict) -> tuple[bool, StabilizerConfig]:
    """``(enabled, design)`` of the run-time mapping (a design file's keys and ``enabled``)."""
    from ship_base.config import load

    return bool(mapping.get("enabled", True)), load(StabilizerConfig, {k: v for k, v in mapping.items() if k != "enabled"}, "stabilizer")


def design_for(cfg: StabilizerConfig, vessel) -> tuple[Optional[FwLqrController], str]:
    """The controller of ``cfg`` on ``vessel``'s linear model and a line for the log; (None, why) if the design fails."""
    from roll_stabilizer.errors import DesignError
    from roll_stabilizer.stabilizer import design_stabilizer, plant_family

    try:
        design = design_stabilizer(cfg, plant_family(vessel), vessel.sample_period)
    except DesignError as exc:
        return None, f"design failed: {exc}"
    return design.controller, (f"{design.method.value} on {[a.value for a in design.actuators]} at {design.design_frequency:.2f} rad/s, "
                               f"designed in {design.design_time * 1e3:.0f} ms; on at t={cfg.switch_on_time:g} s")


def build_core(cfg: StabilizerConfig, vessel, hold_heading: bool) -> tuple[StabilizerCore, str]:
    """Design the gain for ``vessel`` and wrap it in a core; a failed design gives a core without gain.

    Returns the core and a line for the log (the design, or why it failed).
    """
    pods = vessel.model.params.pods
    pod_model = PodShareModel(pods.natural_frequency, pods.damping_ratio, vessel.sample_period)
    controller, message = design_for(cfg, vessel)
    if controller is None:  # run, hold zero and raise the alarm: the bridge must see it
        message += "; fins and pods held at zero"
    return StabilizerCore(controller, pod_model, cfg.switch_on_time, hold_heading), message


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m roll_stabilizer.node --run RUN.yaml``."""
    parser = argparse.ArgumentParser(prog="roll_stabilizer.node", description="Roll stabilizer: LQR / FW-LQR on fins and pods (paper 2).")
    parser.add_argument("--run", required=True, help="run file written by bringup (scenario, design, graph identity)")
    parser.add_argument("--wait-for", nargs="*", default=[T.PLANT, T.RECORDER], help="nodes that must read the command topic before "
                        "the stabilizer listens (default: plant recorder)")
    parser.add_argument("--restarted", action="store_true", help="a restart (nothing to wait for: the stabilizer holds no course)")
    parser.add_argument("--stats", type=Path, help="write what the node saw as JSON here at exit")
    args, ros_args = parser.parse_known_args(argv)

    rosenv.configure()
    try:
        key = rosenv.link_key()
        from ship_sim.scenario import load_run
        from ship_sim.vessel import load_vessel, vessel_info

        spec = load_run(args.run)
        cfg = load_stabilizer_config(spec.scenario.stabilizer)
        design = read_yaml(resolve(spec.scenario.stabilizer, "stabilizer"))
        # the linear model the design needs: the vessel at the run's speed, without its sea
        vessel = load_vessel(vessel_info(spec.scenario.vessel, spec.scenario.speed_kn))
        core, message = build_core(cfg, vessel, hold_heading=T.AUTOPILOT not in spec.scenario.controllers)
    except (ConfigError, AttributeError) as exc:
        print(f"stabilizer: {exc}", file=sys.stderr)
        return 2

    def make() -> StabilizerNode:
        node = StabilizerNode(core, spec.graph_id, key, args.wait_for, controllers=spec.scenario.controllers, design=design,
                              redesign=lambda c: design_for(c, vessel))
        (node.log.info if core.controller is not None else node.log.error)(message)
        return node

    try:
        rosenv.run_node(make, ros_args, stats=args.stats)
    except ConfigError as exc:  # a parameters file with a bad value
        print(f"stabilizer: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
