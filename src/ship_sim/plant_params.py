"""The plant's run-time parameters, ROS-free: the sea (waves or yaw disturbance), its seed and the current.

The plant node declares them as ROS 2 parameters (:mod:`ship_msgs.params`) from the scenario's
raw YAML (:func:`sea_mapping`); a ``ros2 param set`` goes through :func:`context_from`, the same
loader as the scenario's, and the new sea is in force from the next step. Bringup checks a
parameters file against the same lists before any process starts (:mod:`ship_bridge.paramfiles`).
Which parameters a vessel has follows from its model (``MODELS[...].unsupported``): the cruise
ship's waves, the ore carrier's yaw disturbance.
"""

from __future__ import annotations

from dataclasses import dataclass

from ship_base.config import load, setting
from ship_msgs import params
from ship_sim.position import Current
from ship_sim.vessel import MODELS, VesselContext, VesselInfo
from ship_sim.yaw_disturbance import YawDisturbance

#: What the plant only reports (read-only, declared by :class:`ship_sim.node.PlantNode`; a parameters file's are ignored).
INFO_PARAMS = ("vessel", "mode", "rtf", "graph_id")


def sea_params(info: VesselInfo) -> tuple:
    """The plant's run-time parameters: the seed, the current, and the sea or yaw disturbance its model has."""
    from ship_sim.cruise.params import WavesConfig

    out = [params.Param("seed", "seed of the sea's (or the yaw disturbance's) random phases", kind=int, within=_Seed),
           params.Param("current.speed_kn", "speed of the uniform ocean current [kn]; 0: none", within=Current),
           params.Param("current.direction_deg", "direction the current sets towards [deg, compass: 90 sets east]", within=Current)]
    if "waves" not in MODELS[info.model].unsupported:
        out += [params.Param("waves.kind", "none, regular or irregular (ITTC spectrum)", kind=str),
                params.Param("waves.significant_height_m", "significant wave height Hs of the irregular sea [m]", within=WavesConfig),
                params.Param("waves.modal_period_s", "modal period T0 of the ITTC spectrum [s]", within=WavesConfig),
                params.Param("waves.direction_deg", "wave direction relative to the bow [deg], 90: beam sea from port", within=WavesConfig),
                params.Param("waves.amplitude_m", "amplitude of the regular wave [m]", within=WavesConfig),
                params.Param("waves.frequency_rad_s", "frequency of the regular wave [rad/s]", within=WavesConfig)]
    if "yaw_disturbance" not in MODELS[info.model].unsupported:
        out += [params.Param("yaw_disturbance.std_deg_s", "standard deviation of the yaw-rate disturbance r_d (eq. 3) [deg/s]; 0: none",
                             within=YawDisturbance),
                params.Param("yaw_disturbance.correlation_time_s", "correlation time of r_d [s]", within=YawDisturbance)]
    return tuple(out)


def sea_mapping(info: VesselInfo, scenario: dict) -> dict:
    """The plant's run-time mapping from the scenario's raw YAML (absent sections as their defaults: calm, no disturbance)."""
    mapping: dict = {"seed": int(scenario.get("seed", 0)), "current": {"speed_kn": 0.0, "direction_deg": 0.0, **(scenario.get("current") or {})}}
    if "waves" not in MODELS[info.model].unsupported:
        mapping["waves"] = {"kind": "none", "significant_height_m": 3.25, "modal_period_s": 9.7, "direction_deg": 90.0,
                            "amplitude_m": 1.0, "frequency_rad_s": 0.3, **(scenario.get("waves") or {})}
    if "yaw_disturbance" not in MODELS[info.model].unsupported:
        mapping["yaw_disturbance"] = {"std_deg_s": 0.0, "correlation_time_s": 20.0, **(scenario.get("yaw_disturbance") or {})}
    return mapping


@dataclass(frozen=True)
class PlantSea:
    """What the plant's run-time parameters set: the vessel's sea or disturbance, and the current."""

    context: VesselContext
    current: Current


def context_from(mapping: dict) -> PlantSea:
    """The sea of the plant's run-time mapping (a kind ``none``, a std of 0: none)."""
    from ship_sim.cruise.params import WavesConfig

    waves = mapping.get("waves")
    yaw = mapping.get("yaw_disturbance")
    context = VesselContext(
        seed=load(_Seed, {"seed": mapping.get("seed", 0)}, "plant").seed,
        waves=None if not waves or waves.get("kind") == "none" else load(WavesConfig, waves, "waves"),
        yaw_disturbance=None if not yaw or not yaw.get("std_deg_s") else load(YawDisturbance, yaw, "yaw_disturbance"),
    )
    return PlantSea(context, load(Current, mapping.get("current") or {}, "current"))


@dataclass(frozen=True)
class _Seed:
    seed: int = setting("seed", lo=0, hi=2**63 - 1, expect="a non-negative integer seed")
