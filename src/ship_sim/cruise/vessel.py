"""The cruise ship as a :class:`ship_sim.vessel.Vessel` for the plant node.

Joints published (``sensor_msgs/JointState``, SI): ``sway`` (lateral displacement y [m], sway
velocity v [m/s]), ``roll`` (phi [rad], p [rad/s]), ``yaw`` (psi [rad], r [rad/s]), ``fin``
(alpha [rad], rate [rad/s]) and ``pod`` (delta [rad], rate [rad/s]). Commands: ``fin`` and ``pod``
angles [rad], clipped to the actuator limits by :meth:`CruiseShip.step`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Optional

import numpy as np

from ship_base.config import ConfigError
from ship_sim.cruise.model import (ALPHA, DELTA, DELTA_DOT, P, PHI, PSI, R, V, CruiseShipModel, PlantInput,
                                   Y, build_model, derivatives)
from ship_sim.cruise.period_map import FastStep
from ship_sim.cruise.params import COMMAND_NAMES, JOINT_NAMES, STEERING_JOINT, CruiseShipParams, WavesConfig
from ship_sim.cruise.waves import WaveField, realise
from ship_sim.integrate import rk4_substeps


_POSITION = np.array([Y, PHI, PSI, ALPHA, DELTA])  # joint_names order
_VELOCITY = np.array([V, P, R, ALPHA, DELTA_DOT])  # the fin entry is replaced by its rate


@dataclass(frozen=True, eq=False)
class CruiseShip:
    """Model plus a realised sea; deterministic for a given seed."""

    model: CruiseShipModel
    waves: Optional[WaveField] = None
    name: str = "cruise_ship"
    joint_names: tuple[str, ...] = JOINT_NAMES
    command_names: tuple[str, ...] = COMMAND_NAMES
    steering_joint: str = STEERING_JOINT  # the pods steer; the autopilot commands them

    energy_loss = None  # paper 1's resistance coefficients are the ore carrier's: no J for this hull

    @property
    def time_scale(self) -> float:
        """L/U [s] (inf at zero speed)."""
        return self.model.params.hull.length / self.model.speed if self.model.speed > 0 else float("inf")

    @property
    def steering_limit(self) -> float:
        """The autopilot's pod angle limit: the pods' maximum deflection [rad]."""
        return self.pod_limit

    @property
    def sample_period(self) -> float:
        return self.model.params.sample_period

    @property
    def fin_limit(self) -> float:
        return self.model.params.fins.angle_limit

    @property
    def pod_limit(self) -> float:
        return self.model.params.pods.angle_limit

    def wave_elevation(self, t: float) -> float:
        """Wave elevation at the ship (origin amidships) [m]; 0 in calm water."""
        return 0.0 if self.waves is None else float(self.waves.elevation(t))

    def wave_force(self, t: float) -> np.ndarray:
        """(Y_W, K_W, N_W) at ``t`` [N, N m, N m]."""
        return np.zeros(3) if self.waves is None else self.waves.force(t)

    def initial_state(self, heading: float = 0.0) -> np.ndarray:
        x = np.zeros(self.model.n_states)
        x[PSI] = heading
        return x

    def _input(self, u: np.ndarray) -> PlantInput:
        alpha_c = float(np.clip(u[0], -self.fin_limit, self.fin_limit))
        delta_c = float(np.clip(u[1], -self.pod_limit, self.pod_limit))
        return PlantInput(alpha_c=alpha_c, delta_c=delta_c, wave_force=None if self.waves is None else self.waves.force)

    def step_reference(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """One control period by ``p.substeps`` RK4 steps of :func:`~ship_sim.cruise.model.derivatives`: the reference.

        ``u = [fin command, pod command]`` [rad], held and clipped to the limits. ``x`` may have
        leading batch axes.
        """
        p = self.model.params
        return rk4_substeps(derivatives, t, np.asarray(x, dtype=float), self._input(u), self.model, p.sample_period, p.substeps)

    @cached_property
    def _fast(self) -> FastStep:
        return FastStep.build(self.model, self.waves)

    def step(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """One control period with ``u = [fin command, pod command]`` [rad] held (clipped to the limits).

        The same RK4 as :meth:`step_reference`, computed by the precomputed period map of
        :mod:`ship_sim.cruise.period_map` (equal to rounding, about 15x faster). Batched states
        (``x.ndim > 1``) take the reference path.
        """
        x = np.asarray(x, dtype=float)
        if x.ndim != 1:
            return self.step_reference(t, x, u)
        fin_lim, pod_lim = self.fin_limit, self.pod_limit
        alpha_c = min(max(float(u[0]), -fin_lim), fin_lim)
        delta_c = min(max(float(u[1]), -pod_lim), pod_lim)
        return self._fast(t, x, alpha_c, delta_c)

    @cached_property
    def _fin_servo(self) -> tuple[float, float]:
        fp = self.model.params.fins
        return fp.angle_limit, fp.time_constant

    def joint_state(self, t: float, x: np.ndarray, u: Optional[np.ndarray] = None) -> tuple[np.ndarray, np.ndarray]:
        """``(position, velocity)`` for sway, roll, yaw, fin, pod (see the module docstring).

        The fin rate is eq. 10's ``(clip(alpha_c) - alpha) / T_c`` under ``u = [fin command, pod
        command]``, the command in force over the period that ended at ``t`` (the plant passes it);
        without ``u`` the command is taken as the present angle, which gives zero unless alpha is
        beyond the limit.
        """
        x = np.asarray(x, dtype=float)
        position = x[_POSITION]
        velocity = x[_VELOCITY]
        alpha = float(position[3])
        lim, tc = self._fin_servo
        command = alpha if u is None else float(u[0])
        velocity[3] = (min(max(command, -lim), lim) - alpha) / tc
        return position, velocity


def build_cruise_ship(params: CruiseShipParams, seed: int, waves_config: Optional[WavesConfig] = None,
                      name: str = "cruise_ship") -> CruiseShip:
    """Build the vessel from its validated parameters (:func:`ship_sim.vessel.load_vessel` calls this).

    Parameters
    ----------
    params : CruiseShipParams
    seed : int
        Seed of the random wave phases.
    waves_config : WavesConfig, optional
        Scenario waves; None for calm water.
    name : str
        Vessel name.

    Raises
    ------
    ConfigError, HydroDatabaseError, FrequencyRangeError
    """
    model = build_model(params)
    if waves_config is not None and not isinstance(waves_config, WavesConfig):
        raise ConfigError(f"{name}: waves must be a WavesConfig, found {type(waves_config).__name__}")
    waves = None if waves_config is None else realise(waves_config, model.db, model.speed, seed)
    return CruiseShip(model=model, waves=waves, name=name)
