"""The plant's transition, ROS-free: the vessel and its position, one control period at a time.

In the style of Gymnasium's functional environments: a frozen :class:`PlantState` and pure
functions of it, with the model as a parameter (:class:`PlantModel`: the vessel, its speed through
the water, the current) --

- :func:`initial`: the state at t = 0;
- :func:`transition`: one control period with the commands held (the controllers' contributions
  already summed per actuator, :func:`ship_sim.arbitration.command_vector`);
- :func:`observe`: what ``/ship/state`` carries (:class:`Observation`).

The plant node (:mod:`ship_sim.node`) and the ROS-free lockstep loop
(:mod:`ship_bridge.lockstep_loop`) both step with these, so the loop gives the graph's states by
construction. One period: the vessel integrates (``vessel.step``), then the position follows by
the trapezoidal rule on the rates at the period's two ends (:func:`ship_sim.position.step_position`),
each end's heading and sway from the vessel's joints there. The joints
(``vessel.joint_state``, which costs: the cruise ship's evaluates its actuators and its sea) are
computed once per state, when the state is made, and serve both the next period's kinematics and
the observation.

A state is observed with the model that made it (its velocity over ground is in that model's
current): the node puts a new sea or current in at an Integrate, from the next step on.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Optional

import numpy as np

from ship_base.units import NS, wrap_to_2pi
from ship_sim.position import NO_CURRENT, Current, position_rate, step_position
from ship_sim.vessel import Vessel


@dataclass(frozen=True, eq=False)
class PlantModel:
    """What the transition runs on: the parameters of the functional environment.

    Attributes
    ----------
    vessel : ship_sim.vessel.Vessel
        The vessel model in its sea (or yaw disturbance).
    surge : float
        Surge speed through the water U [m/s], constant (``VesselInfo.speed``).
    current : Current
        The ocean current in force.
    """

    vessel: Vessel
    surge: float
    current: Current = NO_CURRENT

    @cached_property
    def period_ns(self) -> int:
        """The control period [integer ns]: the stamps' step."""
        return int(round(self.vessel.sample_period * NS))

    @cached_property
    def _yaw_sway(self) -> tuple[int, Optional[int]]:
        names = self.vessel.joint_names
        return names.index("yaw"), names.index("sway") if "sway" in names else None  # the Nomoto model has no sway


@dataclass(frozen=True, eq=False)
class PlantState:
    """One state of the plant.

    Attributes
    ----------
    t_ns : int
        Sim time [ns], the state's stamp.
    x : ndarray
        The vessel's state (its model's vector).
    u : tuple of float
        The commands in force, in the vessel's command order [rad] (the actuator rates in the
        joints depend on them).
    north_east : ndarray, shape (2,)
        Position (north, east) in odom_ned [m].
    position, velocity : ndarray
        ``vessel.joint_state`` of this state: the vessel's joints [SI], heading unwrapped.
    """

    t_ns: int
    x: np.ndarray
    u: tuple[float, ...]
    north_east: np.ndarray
    position: np.ndarray
    velocity: np.ndarray


@dataclass(frozen=True)
class Observation:
    """What ``/ship/state`` carries of one state (:func:`observe`).

    Attributes
    ----------
    t_ns : int
        Sim time [ns], the state's stamp.
    position, velocity : list of float
        The vessel's joints (its ``joint_names``) [SI], heading compass-wrapped [rad, 0..2 pi).
    north, east : float
        Position in odom_ned [m] (the joints ``north``, ``east``).
    north_dot, east_dot : float
        Velocity over ground [m/s] (their velocities): through the water plus the current.
    heading, yaw_rate : float
        The yaw joint: heading [rad, 0..2 pi) and rate [rad/s].
    sway : float
        Sway velocity through the water [m/s], positive to starboard (0 where the model has none).
    """

    t_ns: int
    position: list
    velocity: list
    north: float
    east: float
    north_dot: float
    east_dot: float
    heading: float
    yaw_rate: float
    sway: float


def _heading_sway(model: PlantModel, position: np.ndarray, velocity: np.ndarray) -> tuple[float, float]:
    """(psi [rad], v [m/s]) of a state's joints: what the position kinematics need."""
    i_yaw, i_sway = model._yaw_sway
    return float(position[i_yaw]), 0.0 if i_sway is None else float(velocity[i_sway])


def initial(model: PlantModel, heading: float = 0.0, start: tuple[float, float] = (0.0, 0.0)) -> PlantState:
    """The plant at t = 0: the vessel at rest on ``heading`` [rad] at ``start`` (north, east) [m], no command."""
    vessel = model.vessel
    x = vessel.initial_state(heading)
    u = (0.0,) * len(vessel.command_names)
    position, velocity = vessel.joint_state(0.0, x, u)
    return PlantState(0, x, u, np.array(start, dtype=float), position, velocity)


def transition(model: PlantModel, state: PlantState, u: tuple[float, ...]) -> PlantState:
    """The plant one control period after ``state`` with the commands ``u`` [rad] held (vessel command order).

    The vessel steps, then the position follows by the trapezoidal rule between the two states'
    headings and sways, at ``model.surge`` in ``model.current`` (module docstring).
    """
    vessel = model.vessel
    t_ns = state.t_ns + model.period_ns
    x = vessel.step(state.t_ns / NS, state.x, u)
    position, velocity = vessel.joint_state(t_ns / NS, x, u)
    north_east = step_position(state.north_east, _heading_sway(model, state.position, state.velocity), _heading_sway(model, position, velocity),
                               model.surge, vessel.sample_period, model.current)
    return PlantState(t_ns, x, u, north_east, position, velocity)


def observe(model: PlantModel, state: PlantState) -> Observation:
    """What ``/ship/state`` carries of ``state``: the joints, the heading compass-wrapped, position and velocity over ground.

    The model keeps the heading unwrapped (a turn accumulates it); the published heading is a
    compass heading. The velocity over ground is :func:`ship_sim.position.position_rate` of the
    state's heading and sway at ``model.surge`` in ``model.current``.
    """
    i_yaw, i_sway = model._yaw_sway
    position, velocity = state.position.tolist(), state.velocity.tolist()
    psi, sway = position[i_yaw], 0.0 if i_sway is None else velocity[i_sway]
    north_dot, east_dot = position_rate(psi, model.surge, sway, model.current)
    position[i_yaw] = wrap_to_2pi(psi)
    return Observation(state.t_ns, position, velocity, float(state.north_east[0]), float(state.north_east[1]), float(north_dot), float(east_dot),
                       position[i_yaw], velocity[i_yaw], sway)
