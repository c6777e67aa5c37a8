"""The graph's lockstep loop in one process, ROS-free: the plant's transition, the controllers' cores.

What a lockstep graph does each control period, in its order, with the functions and objects its
nodes run: the officer's orders due at the step go to the autopilot (:class:`ship_sim.console.Console`),
the state of step k goes out (:func:`ship_sim.plant.observe`), every controller answers it, their
contributions to one actuator add up (:func:`ship_sim.arbitration.command_vector`), and the plant
steps one period (:func:`ship_sim.plant.transition`). The campaign's fast engine
(:mod:`ship_bridge.campaign.engines`) and the track reproduction (:mod:`ship_bridge.reproduce.track`)
run on it; both give the graph's logs to the last bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterator, Optional

from ship_autopilot.core import AutopilotCore, Nav, Reply
from ship_msgs import topics as T
from ship_sim.arbitration import command_vector
from ship_sim.console import Console
from ship_sim.plant import Observation, PlantModel, initial, observe, transition
from ship_sim.position import NO_CURRENT


@dataclass(frozen=True)
class LoopState(Observation):
    """One state of the loop as ``/ship/state`` carries it (:class:`ship_sim.plant.Observation`) and the autopilot's answer.

    Attributes
    ----------
    reply : Reply
        The autopilot core's answer.
    """

    reply: Reply


def lockstep(scenario, vessel, info, autopilot: AutopilotCore, stabilizer: Any = None, t_end: Optional[float] = None) -> Iterator[LoopState]:
    """The states of a lockstep run of ``scenario`` from t = 0 to ``t_end`` (default its duration), each answered.

    Parameters
    ----------
    scenario : ship_sim.scenario.Scenario
        Its setpoints, initial heading and position, current and duration are used.
    vessel : ship_sim.vessel.Vessel
        Built for the scenario (:func:`ship_sim.vessel.load_vessel`).
    info : ship_sim.vessel.VesselInfo
    autopilot : AutopilotCore
        Given a route beforehand, it steers it (track mode).
    stabilizer : roll_stabilizer core, optional
        ``stabilizer.state(t_ns, joints)`` gives its actuators' contributions; None: none.
    """
    names = vessel.joint_names
    steer, stab = info.actuators_of(T.AUTOPILOT), info.actuators_of(T.STABILIZER)
    dt = vessel.sample_period
    n = int(round((scenario.duration if t_end is None else t_end) / dt))
    console = Console(scenario.setpoints)  # the officer's orders fall due at the graph's steps
    model = PlantModel(vessel, info.speed, scenario.current or NO_CURRENT)
    state = initial(model, scenario.initial_heading, scenario.start_position)
    for k in range(n + 1):
        t_ns = state.t_ns
        for event in console.due(t_ns):
            autopilot.set_course(console.order(event.course), t_ns)  # in radians, compass-wrapped, as the console publishes it
        obs = observe(model, state)
        reply = autopilot.state(t_ns, obs.heading, obs.yaw_rate, Nav(obs.north, obs.east, obs.north_dot, obs.east_dot))
        yield LoopState(**vars(obs), reply=reply)
        if k == n:
            break
        contrib = [dict(zip(steer, (reply.command,)))]
        if stabilizer is not None:
            contrib.append(dict(zip(stab, stabilizer.state(t_ns, dict(zip(names, zip(obs.position, obs.velocity)))).tolist())))
        state = transition(model, state, command_vector(contrib, vessel.command_names))
