"""Vessels by name (``config/vessels``): particulars without the model, the model for the plant.

- :func:`vessel_info` reads a vessel file into a :class:`VesselInfo`: what the rest of the graph
  needs to know about a ship (joints, actuators, the steering actuator and its limit, control
  period, time scale, the bridge it sails with). It validates the whole file but builds no model,
  so the autopilot and bringup never load the cruise ship's hydrodynamics.
- :func:`load_vessel` builds the model a plant integrates (a :class:`Vessel`): done once per run,
  in the plant's process, and by scripts that simulate without the graph.

A vessel file names its ``model`` (the one place a model is chosen by name: :data:`MODELS`) and
its ``bridge``: the controllers, gains and controller settings it sails with unless a scenario
says otherwise, so no vessel ever runs another's gains.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Literal, Optional, Protocol

import numpy as np

from ship_base.config import ConfigError, load, read_yaml, resolve, setting
from ship_msgs import topics as T

#: The controllers a scenario or a vessel's bridge may name (from the contract's declarations).
ControllerName = Literal[tuple(T.CONTROLLERS)]  # type: ignore[valid-type]


class Vessel(Protocol):
    """Interface between a vessel model and the plant node.

    Attributes
    ----------
    name : str
        Vessel name (the config file's stem).
    joint_names : tuple of str
        Names published in ``/ship/state`` (a ``sensor_msgs/JointState``), in order.
    command_names : tuple of str
        Actuators the vessel accepts commands for, in the order of ``u`` in :meth:`step`.
    sample_period : float
        Control period [s].
    steering_joint : str
        The actuator the autopilot commands (``rudder``; ``pod`` on the cruise ship).
    steering_limit : float
        Angle limit of that actuator [rad]; the autopilot clips its command to it.
    time_scale : float
        L/U [s], the unit of non-dimensional time (for the energy-loss index).
    energy_loss : EnergyLossCoefficients or None
        Resistance coefficients of paper 1's J, where the vessel has them.
    """

    name: str
    joint_names: tuple[str, ...]
    command_names: tuple[str, ...]
    sample_period: float
    steering_joint: str
    steering_limit: float
    time_scale: float
    energy_loss: Any

    def initial_state(self, heading: float = 0.0) -> np.ndarray:
        """State at rest on ``heading`` [rad]."""

    def step(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """State one control period after ``t`` with commands ``u`` [SI] held."""

    def joint_state(self, t: float, x: np.ndarray, u: Optional[np.ndarray] = None) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity of each joint in ``joint_names`` [SI]; ``u``: the commands in force (actuator rates)."""


#: The instruments that pass the plant's true state through (``config/sensors/ideal.yaml``): the controllers then read
#: ``/ship/state`` itself, and no sensors node runs.
IDEAL_SENSORS = "ideal"

#: Sea states by their WMO code: significant height [m] and most probable modal period [s] (ITTC; paper 2's SS5).
SEA_STATES = {"ss3": (0.88, 7.5), "ss4": (1.88, 8.8), "ss5": (3.25, 9.7), "ss6": (5.0, 12.4), "ss7": (7.5, 15.0)}
SeaName = Literal[("calm", *SEA_STATES)]  # type: ignore[valid-type]


@dataclass(frozen=True)
class BridgeDefaults:
    """The bridge a vessel sails with (vessel file, block ``bridge``), unless a scenario says otherwise.

    Attributes
    ----------
    controllers : tuple of str
        Controller nodes of a live run of this vessel.
    gains : str
        Autopilot gains in ``config/gains``.
    autopilot : str
        Autopilot settings in ``config/autopilot``.
    stabilizer : str
        Stabilizer design in ``config/stabilizer``.
    live_sea : str
        The sea of a live run of this vessel without sea flags: ``calm`` or a sea state ``ss3`` .. ``ss7``
        (beam seas; a scenario names its own sea).
    sensors : str
        The instruments of a live run of this vessel (``config/sensors``; a scenario names its own,
        by default ``ideal``: the papers' full state).
    """

    controllers: tuple[ControllerName, ...] = setting("controllers", default=(T.AUTOPILOT,))
    gains: str = setting("gains", expect="a gains name from config/gains", default="default")
    autopilot: str = setting("autopilot", expect="a settings name from config/autopilot", default="default")
    stabilizer: str = setting("stabilizer", expect="a design name from config/stabilizer", default="default")
    live_sea: SeaName = setting("live_sea", expect="calm or a sea state ss3..ss7", default="calm")
    sensors: str = setting("sensors", expect="a sensor suite from config/sensors, or ideal", default=IDEAL_SENSORS)

    def __post_init__(self) -> None:
        resolve(self.sensors, "sensors")
        resolve(self.gains, "gains")
        resolve(self.autopilot, "autopilot")
        if T.STABILIZER in self.controllers:
            resolve(self.stabilizer, "stabilizer")


@dataclass(frozen=True)
class VesselInfo:
    """A vessel's particulars, read from its file without building its model.

    Attributes
    ----------
    name : str
        The vessel file's stem.
    model : str
        The ``model`` key of the file.
    joint_names, command_names : tuple of str
        As in :class:`Vessel`.
    steering_joint : str
        The actuator the autopilot commands.
    steering_limit : float
        Its angle limit [rad].
    sample_period : float
        Control period [s].
    time_scale : float
        L/U [s] (inf at zero speed).
    energy_loss : EnergyLossCoefficients or None
        Paper 1's resistance coefficients, where the vessel has them.
    speed_kn : float or None
        Forward speed [kn] where the model is speed dependent.
    speed : float
        Surge speed through the water U [m/s] (constant in both models): the plant's position
        kinematics and track control's wheel-over planning use it.
    bridge : BridgeDefaults
    params : object
        The validated parameters dataclass of the file.
    """

    name: str
    model: str
    joint_names: tuple[str, ...]
    command_names: tuple[str, ...]
    steering_joint: str
    steering_limit: float
    sample_period: float
    time_scale: float
    energy_loss: Any
    speed_kn: Optional[float]
    speed: float
    bridge: BridgeDefaults
    params: Any

    @property
    def state_names(self) -> tuple[str, ...]:
        """The joints of this vessel's ``/ship/state``: the model's, then the plant's position (north, east)."""
        return self.joint_names + T.POSITION_JOINTS

    @property
    def models_roll(self) -> bool:
        return "roll" in self.joint_names

    def actuators_of(self, role: str) -> tuple[str, ...]:
        """The actuators controller ``role`` commands on this vessel (empty: nothing to command)."""
        return T.CONTROLLERS[role].actuators(self.steering_joint, self.command_names)


@dataclass(frozen=True)
class VesselContext:
    """What a scenario adds to a vessel file: seed, disturbances, speed.

    Attributes
    ----------
    seed : int
        Seed of every random process of the vessel (yaw disturbance, wave phases).
    yaw_disturbance : YawDisturbance, optional
        Random yaw-rate disturbance of paper 1 (ore carrier).
    waves : WavesConfig, optional
        Sea of paper 2 (cruise ship); None for calm water.
    speed_kn : float, optional
        Speed override [kn] where the model is speed dependent (cruise ship).
    """

    seed: int = 0
    yaw_disturbance: Any = None
    waves: Any = None
    speed_kn: Optional[float] = None


def _ore_carrier_info(data: dict[str, Any], where: str, name: str, speed_kn: Optional[float]) -> tuple[Any, dict[str, Any]]:
    from ship_sim.ore_carrier import JOINT_NAMES, OreCarrierParams

    if speed_kn is not None:
        raise ConfigError(f"{where} the ore carrier of paper 1 has no speed_kn model (its speed is speed_m_s in the vessel file)")
    p = load(OreCarrierParams, data, where)
    return p, dict(joint_names=JOINT_NAMES, command_names=("rudder",), steering_joint="rudder", steering_limit=p.steering.angle_limit,
                   sample_period=p.sample_period, time_scale=p.time_scale, energy_loss=p.energy_loss, speed_kn=None,
                   speed=p.speed)


def _cruise_ship_info(data: dict[str, Any], where: str, name: str, speed_kn: Optional[float]) -> tuple[Any, dict[str, Any]]:
    from ship_base.units import KNOT
    from ship_sim.cruise.params import COMMAND_NAMES, JOINT_NAMES, STEERING_JOINT, CruiseShipParams

    p = load(CruiseShipParams, data if speed_kn is None else {**data, "speed_kn": speed_kn}, where)
    return p, dict(joint_names=JOINT_NAMES, command_names=COMMAND_NAMES, steering_joint=STEERING_JOINT, steering_limit=p.pods.angle_limit,
                   sample_period=p.sample_period, time_scale=p.hull.length / p.speed if p.speed > 0 else float("inf"),
                   energy_loss=None, speed_kn=p.speed / KNOT, speed=p.speed)


def _build_ore_carrier(info: VesselInfo, ctx: VesselContext, where: str) -> Vessel:
    from ship_sim.ore_carrier import OreCarrier

    disturbance = None if ctx.yaw_disturbance is None else ctx.yaw_disturbance.realise(ctx.seed)
    return OreCarrier(params=info.params, disturbance=disturbance, name=info.name)


def _build_cruise_ship(info: VesselInfo, ctx: VesselContext, where: str) -> Vessel:
    from ship_sim.cruise.vessel import build_cruise_ship

    return build_cruise_ship(info.params, ctx.seed, ctx.waves, name=info.name)


def _ore_carrier_disturbed(vessel, ctx: VesselContext):
    from dataclasses import replace

    return replace(vessel, disturbance=None if ctx.yaw_disturbance is None else ctx.yaw_disturbance.realise(ctx.seed))


def _cruise_ship_disturbed(vessel, ctx: VesselContext):
    from dataclasses import replace

    from ship_sim.cruise.waves import realise

    m = vessel.model
    return replace(vessel, waves=None if ctx.waves is None else realise(ctx.waves, m.db, m.speed, ctx.seed))


@dataclass(frozen=True)
class Model:
    """A vessel model by its ``model`` key: how to read its particulars, how to build it, what it can be disturbed by.

    ``unsupported`` maps a :class:`VesselContext` field the model does not have to the reason;
    ``disturbed(vessel, context)`` is the same vessel in another sea or disturbance (the model kept).
    """

    particulars: Callable[[dict[str, Any], str, str, Optional[float]], tuple[Any, dict[str, Any]]]
    build: Callable[[VesselInfo, VesselContext, str], Vessel]
    unsupported: dict[str, str]
    disturbed: Callable[[Vessel, VesselContext], Vessel]


#: Vessel models by the ``model`` key of a vessel file: the one place a model is chosen by name.
MODELS: dict[str, Model] = {
    "nomoto_ore_carrier": Model(_ore_carrier_info, _build_ore_carrier, {"waves": "the ore carrier of paper 1 has no waves model"},
                                _ore_carrier_disturbed),
    "bem_cruise_ship": Model(_cruise_ship_info, _build_cruise_ship,
                             {"yaw_disturbance": "the cruise ship is disturbed by its waves, not by a yaw_disturbance"},
                             _cruise_ship_disturbed),
}


def check_context(info: VesselInfo, context: VesselContext, where: str = "") -> None:
    """Refuse a scenario setting the vessel's model does not have.

    Raises
    ------
    ConfigError
    """
    for name, reason in MODELS[info.model].unsupported.items():
        if getattr(context, name) is not None:
            raise ConfigError(f"{where or info.name + ':'} {reason}; remove {name} from the scenario")


def read_vessel_file(name_or_path: str | Path) -> tuple[Path, str, dict[str, Any], dict[str, Any]]:
    """``(path, model, bridge mapping, parameter mapping)`` of a vessel file, the model name checked.

    The parameter mapping is what the model's parameters dataclass loads (scripts that vary a
    parameter edit it and load it themselves).
    """
    path = resolve(name_or_path, "vessels")
    data = read_yaml(path)
    if not isinstance(data, dict) or "model" not in data:
        raise ConfigError(f"{path}: expected a mapping with a 'model' key (one of: {', '.join(sorted(MODELS))})")
    data = dict(data)
    model = data.pop("model")
    if model not in MODELS:
        raise ConfigError(f"{path}: model: unknown vessel model {model!r}; expected one of: {', '.join(sorted(MODELS))}")
    return path, model, data.pop("bridge", None) or {}, data


def vessel_info(name_or_path: str | Path, speed_kn: Optional[float] = None) -> VesselInfo:
    """Read and validate ``config/vessels/<name>.yaml`` (or a path) without building the model.

    Parameters
    ----------
    name_or_path : str or Path
    speed_kn : float, optional
        Speed override [kn] (speed-dependent models only).

    Raises
    ------
    ConfigError
        Unknown vessel, missing file, unknown ``model``, invalid parameters or bridge defaults.
    """
    path, model, bridge_data, data = read_vessel_file(name_or_path)
    bridge = load(BridgeDefaults, bridge_data, f"{path}: bridge")
    params, fields = MODELS[model].particulars(data, f"{path}:", path.stem, speed_kn)
    info = VesselInfo(name=path.stem, model=model, bridge=bridge, params=params, **fields)
    for role in bridge.controllers:
        if not info.actuators_of(role):
            raise ConfigError(f"{path}: bridge: controllers: the {role} has nothing to command on this vessel "
                              f"(it owns {list(T.CONTROLLERS[role].owns)}; the vessel's actuators are {list(info.command_names)})")
    return info


def load_vessel(name_or_path: str | Path | VesselInfo, context: VesselContext = VesselContext()) -> Vessel:
    """Build the vessel model of ``config/vessels/<name>.yaml`` (or a path, or its :class:`VesselInfo`).

    Parameters
    ----------
    name_or_path : str, Path or VesselInfo
    context : VesselContext
        Seed, disturbances and speed from the scenario.

    Raises
    ------
    ConfigError
        See :func:`vessel_info`; also a scenario setting the model does not have.
    """
    info = name_or_path if isinstance(name_or_path, VesselInfo) else vessel_info(name_or_path, context.speed_kn)
    check_context(info, context)
    return MODELS[info.model].build(info, context, f"{info.name}:")


def load_cruise_ship(name_or_path: str = "cruise_ship", seed: int = 0, waves_config: Any = None, speed_kn: Optional[float] = None):
    """Convenience for scripts and tests: :func:`load_vessel` of a cruise-ship file, as a ``CruiseShip``."""
    from ship_sim.cruise.vessel import CruiseShip

    vessel = load_vessel(name_or_path, VesselContext(seed=seed, waves=waves_config, speed_kn=speed_kn))
    if not isinstance(vessel, CruiseShip):
        raise ConfigError(f"{name_or_path}: expected a cruise-ship vessel file (model: bem_cruise_ship)")
    return vessel


def load_model(speed_kn: Optional[float] = None, name_or_path: str = "cruise_ship"):
    """The ``CruiseShipModel`` of the vessel file at ``speed_kn`` (default: the file's speed)."""
    return load_cruise_ship(name_or_path, speed_kn=speed_kn).model
