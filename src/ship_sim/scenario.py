"""Scenarios: a vessel, its initial state, a setpoint schedule, disturbances, duration and seed; and the run.

``config/scenarios/NAME.yaml`` is loaded into :class:`Scenario`. Times are seconds of sim time
from the start; courses are compass degrees (human edge) and become radians here. What a scenario
leaves out of the bridge (controllers, gains, controller settings) is the vessel's
(:class:`ship_sim.vessel.BridgeDefaults`), filled in at load.

A :class:`RunSpec` is what bringup hands every node of one graph (a file in the run's log
directory): the complete scenario, lockstep or live, the real-time factor and the graph's
identity. Every node reads its part of it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

from ship_base.config import ConfigError, load, read_yaml, resolve, setting
from ship_base.geodesy import Datum
from ship_msgs import topics as T

from ship_base.units import DEG
from ship_sim.cruise.params import WavesConfig
from ship_sim.yaw_disturbance import YawDisturbance
from ship_sim.position import Current
from ship_sim.route import Route, TrackError
from ship_sim.vessel import IDEAL_SENSORS, ControllerName, VesselContext, vessel_info


@dataclass(frozen=True)
class SetpointEvent:
    """At ``time`` [s] the officer sets course ``course`` [rad] (YAML: ``time_s``, ``course_deg``)."""

    time: float = setting("time_s", lo=0.0, expect="a time in s from the start")
    course: float = setting("course_deg", scale=DEG, lo=-1e6, hi=1e6, expect="a compass course in deg")


@dataclass(frozen=True)
class Waypoint:
    """A position in the NED plane [m] (YAML ``north_m``, ``east_m``): a waypoint, or the ship's start."""

    north: float = setting("north_m", lo=-1e7, hi=1e7, expect="a north position in m")
    east: float = setting("east_m", lo=-1e7, hi=1e7, expect="an east position in m")


@dataclass(frozen=True)
class Scenario:
    """A complete run of the graph.

    Attributes
    ----------
    name : str
        Scenario name (file stem), used for the log directory.
    vessel : str
        Vessel name in ``config/vessels`` (checked at load).
    duration : float or None
        Sim time to run [s]; None runs until stopped (live).
    seed : int
        Seed of every random process in the run.
    initial_heading : float
        Heading at t = 0 [rad].
    setpoints : tuple of SetpointEvent
        Course schedule, in time order.
    yaw_disturbance : YawDisturbance or None
        Random yaw-rate disturbance r_d of paper 1, eq. 3.
    controllers : tuple of str
        Controller nodes to run (and, in lockstep, to wait for); default the vessel's bridge.
    gains : str
        Autopilot gains file in ``config/gains``; default the vessel's.
    waves : WavesConfig or None
        Sea state (cruise ship); None for calm water.
    speed_kn : float or None
        Ship speed [kn] where the vessel model is speed dependent (cruise ship: 7 or 23).
    initial_position : Waypoint or None
        The ship's position at t = 0 (north, east) [m]; None: the origin.
    current : Current or None
        A uniform ocean current (YAML ``speed_kn``, ``direction_deg`` it sets towards); None: none.
    route : tuple of Waypoint
        Waypoints of a track to follow from t = 0 (the autopilot's track mode); empty: heading
        mode, steered by ``setpoints``. A route and setpoints exclude each other.
    stabilizer : str
        Stabilizer design file in ``config/stabilizer``; default the vessel's.
    autopilot : str
        Autopilot settings (course reference, alarms) in ``config/autopilot``; default the vessel's.
    sensors : str
        The instruments the controllers read (``config/sensors``): ``ideal`` (the default: the papers'
        full state), the controllers read the plant's ``/ship/state``; any other suite, a sensors node
        reads it and the autopilot steers on ``/sensors/measurements`` through its wave filter.
    parameters : tuple of str
        Parameters files for the nodes: what ``ros2 param dump /autopilot`` writes (``/autopilot:
        {ros__parameters: {...}}``; one per node, or several nodes in one file), handed to every
        node as ``--params-file``; the nodes check every value as a ``ros2 param set`` of it.
        YAML: a path or a list of paths, relative to the scenario file.
    datum : Datum or None
        Where the NED origin lies on the Earth (YAML ``datum: {lat_deg, lon_deg}``): the NMEA
        gateway's positions and a GPX route's waypoints; None: :data:`ship_base.geodesy.DEFAULT_DATUM`.
        A scenario may give its route as a GPX file instead (YAML ``route_gpx``: a name in
        ``config/routes`` or a path relative to the scenario file; :func:`scenario_data`).
    """

    vessel: str = setting("vessel", expect="a vessel name from config/vessels")
    controllers: tuple[ControllerName, ...] = setting("controllers")
    gains: str = setting("gains", expect="a gains name from config/gains")
    stabilizer: str = setting("stabilizer", expect="a design name from config/stabilizer")
    autopilot: str = setting("autopilot", expect="a settings name from config/autopilot")
    duration: Optional[float] = setting("duration_s", lo=0.0, hi=1e7, lo_open=True, expect="a positive duration in s", default=None)
    seed: int = setting("seed", lo=0, hi=2**63 - 1, expect="a non-negative integer seed", default=0)
    initial_heading: float = setting("initial_heading_deg", scale=DEG, lo=-360.0, hi=360.0, default=0.0)
    setpoints: tuple[SetpointEvent, ...] = setting("setpoints", default=())
    yaw_disturbance: Optional[YawDisturbance] = setting("yaw_disturbance", default=None)
    waves: Optional[WavesConfig] = setting("waves", default=None)
    speed_kn: Optional[float] = setting("speed_kn", lo=0.0, hi=40.0, expect="a ship speed in kn", default=None)
    initial_position: Optional[Waypoint] = setting("initial_position", default=None)
    current: Optional[Current] = setting("current", default=None)
    route: tuple[Waypoint, ...] = setting("route", default=())
    parameters: tuple[str, ...] = setting("parameters", expect="parameters files (ros2 param dumps of the nodes)", default=())
    datum: Optional[Datum] = setting("datum", default=None)
    sensors: str = setting("sensors", expect="a sensor suite from config/sensors, or ideal", default=IDEAL_SENSORS)
    name: str = setting("name", default="scenario")

    def __post_init__(self) -> None:
        named("vessel", self.vessel, "vessels")  # unknown vessel -> ConfigError listing the known ones
        named("gains", self.gains, "gains")
        if T.STABILIZER in self.controllers:
            named("stabilizer", self.stabilizer, "stabilizer")
        named("autopilot", self.autopilot, "autopilot")
        named("sensors", self.sensors, "sensors")
        times = [e.time for e in self.setpoints]
        if times != sorted(times):
            raise ConfigError(f"setpoints: expected increasing time_s, found {times}")
        if len(set(self.controllers)) != len(self.controllers):
            raise ConfigError(f"controllers: expected each controller once, found {list(self.controllers)}")
        for path in self.parameters:
            check_parameters_file(Path(path))
        if self.route:
            if self.setpoints:
                raise ConfigError("route: a scenario follows a route or a setpoint schedule; found both (remove setpoints or route)")
            try:
                self.track_route()
            except TrackError as exc:
                raise ConfigError(str(exc)) from None

    def track_route(self) -> Optional[Route]:
        """The route as track control takes it, or None (no route)."""
        return Route([(w.north, w.east) for w in self.route]) if self.route else None

    @property
    def measured(self) -> bool:
        """True if the controllers read instruments (a sensors node runs), False if they read the true state."""
        return self.sensors != IDEAL_SENSORS

    @property
    def start_position(self) -> tuple[float, float]:
        """(north, east) at t = 0 [m]."""
        p = self.initial_position
        return (0.0, 0.0) if p is None else (p.north, p.east)

    def vessel_context(self) -> VesselContext:
        """What this scenario adds to its vessel file."""
        return VesselContext(seed=self.seed, yaw_disturbance=self.yaw_disturbance, waves=self.waves, speed_kn=self.speed_kn)


def named(key: str, name_or_path: str, folder: str, suffix: str = ".yaml") -> Path:
    """:func:`ship_base.config.resolve`, its error naming the key the name came from."""
    try:
        return resolve(name_or_path, folder, suffix)
    except ConfigError as exc:
        raise ConfigError(f"{key}: {exc}") from None


def check_parameters_file(path: Path) -> dict:
    """A parameters file must be YAML with ``<node>: {ros__parameters: {...}}`` entries; returns its mapping.

    Raises
    ------
    ConfigError
    """
    data = read_yaml(path)
    if not isinstance(data, dict) or not data:
        raise ConfigError(f"{path}: expected a ros2 parameters file (node names with ros__parameters), found {str(data)[:60]!r}")
    for node, body in data.items():
        if not isinstance(body, dict) or not isinstance(body.get("ros__parameters"), dict):
            raise ConfigError(f"{path}: {node}: expected a mapping with ros__parameters, as ros2 param dump writes it")
    return data


#: Scenario keys a scenario may leave to its vessel's bridge (:class:`ship_sim.vessel.BridgeDefaults`).
BRIDGE_KEYS = ("controllers", "gains", "autopilot", "stabilizer")


def complete(data: dict[str, Any], where: str) -> dict[str, Any]:
    """A scenario mapping with what it leaves out of the bridge taken from its vessel, checked against the vessel.

    Raises
    ------
    ConfigError
        Unknown vessel, or a controller with nothing to command on it.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{where.rstrip(':')}: expected a mapping of keys to values, found {data!r}")
    if "vessel" not in data:
        raise ConfigError(f"{where} vessel: missing; expected a vessel name from config/vessels")
    if isinstance(data["vessel"], str):
        try:
            resolve(data["vessel"], "vessels")
        except ConfigError as exc:
            raise ConfigError(f"{where} vessel: {exc}") from None
    speed = data.get("speed_kn")
    info = vessel_info(data["vessel"], speed if isinstance(speed, (int, float)) and not isinstance(speed, bool) else None)
    out = dict(data)
    for key in BRIDGE_KEYS:
        if out.get(key) is None:
            value = getattr(info.bridge, key)
            out[key] = list(value) if isinstance(value, tuple) else value
    for role in out["controllers"] if isinstance(out["controllers"], list) else ():
        if role in T.CONTROLLERS and not info.actuators_of(role):
            raise ConfigError(f"{where} controllers: the {role} has nothing to command on {info.name} "
                              f"(its actuators are {list(info.command_names)})")
    return out


def scenario_data(name_or_path: str | Path, seed: int | None = None) -> tuple[dict[str, Any], str]:
    """The complete mapping of a scenario file (``seed`` overrides the file's) and where it came from."""
    path = resolve(name_or_path, "scenarios")
    data = read_yaml(path)
    where = f"{path}:"
    data = complete(data, where)
    data.setdefault("name", path.stem)
    if isinstance(data.get("parameters"), str):
        data["parameters"] = [data["parameters"]]
    if isinstance(data.get("parameters"), list):  # relative to the scenario file
        data["parameters"] = [str((path.parent / f).resolve()) if isinstance(f, str) else f for f in data["parameters"]]
    if "route_gpx" in data:
        data["route"] = gpx_route(data.pop("route_gpx"), data, path.parent, where)
    if seed is not None:
        data["seed"] = seed
    return data, where


def gpx_route(name_or_path: Any, data: dict[str, Any], folder: Path, where: str) -> list[dict[str, float]]:
    """The waypoints of a scenario's ``route_gpx`` (:func:`ship_nmea.gpx.read_route`, at the scenario's datum) as its ``route``.

    Raises
    ------
    ConfigError
        Both ``route`` and ``route_gpx``, an unknown route name, a file that is no GPX route, a bad datum.
    """
    from ship_nmea.gpx import GpxError, read_route

    if "route" in data:
        raise ConfigError(f"{where} route_gpx: a scenario gives its route as route or as route_gpx; found both")
    if not isinstance(name_or_path, str) or not name_or_path:
        raise ConfigError(f"{where} route_gpx: expected a route name in config/routes or a GPX file, found {name_or_path!r}")
    local = folder / name_or_path
    file = local if local.suffix == ".gpx" and local.is_file() else named("route_gpx", name_or_path, "routes", ".gpx")
    datum = load(Datum, data["datum"], f"{where} datum") if data.get("datum") is not None else Datum()
    try:
        route = read_route(file, datum)
    except (GpxError, OSError) as exc:
        raise ConfigError(f"{where} route_gpx: {exc}") from None
    return [{"north_m": float(n), "east_m": float(e)} for n, e in route.waypoints]


def load_scenario(name_or_path: str | Path, seed: int | None = None) -> Scenario:
    """Load a scenario by name (``config/scenarios/NAME.yaml``) or path; ``seed`` overrides the file's."""
    data, where = scenario_data(name_or_path, seed)
    return load(Scenario, data, where)


#: The highest real-time factor of a live run (0.1 ms of wall time per 0.1 s step; more is a typing error, not a run).
MAX_RTF = 1000.0


@dataclass(frozen=True)
class RunSpec:
    """What bringup tells every node of one graph (``<log dir>/run.yaml``).

    Attributes
    ----------
    scenario : Scenario
        Complete (the vessel's defaults filled in).
    graph_id : str
        The graph's identity, the prefix of every stamped message's ``frame_id``
        (:func:`ship_msgs.topics.graph_frame`).
    lockstep : bool
        Lockstep (True) or live wall-clock stepping.
    rtf : float
        Real-time factor of a live run.
    """

    scenario: Scenario = setting("scenario")
    graph_id: str = setting("graph_id", expect="a graph identity (letters, digits, _)")
    lockstep: bool = setting("lockstep", default=True)
    rtf: float = setting("rtf", lo=0.0, hi=MAX_RTF, lo_open=True, expect="a positive real-time factor", default=1.0)

    def __post_init__(self) -> None:
        if not self.graph_id.replace("_", "").isalnum():
            raise ConfigError(f"graph_id: expected letters, digits and _, found {self.graph_id!r}")
        if self.lockstep and self.scenario.duration is None:
            raise ConfigError("duration_s: a lockstep run needs a duration; expected a positive duration in s (or run it --live)")


def write_run(path: Path, scenario_mapping: dict[str, Any], graph_id: str, lockstep: bool, rtf: float) -> RunSpec:
    """Validate and write a run file; returns what the nodes will read from it."""
    import yaml

    doc = {"graph_id": graph_id, "lockstep": lockstep, "rtf": float(rtf), "scenario": scenario_mapping}
    spec = load(RunSpec, doc, f"{path}:")
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return spec


def load_run(path: str | Path) -> RunSpec:
    """Read a run file written by :func:`write_run`."""
    return load(RunSpec, read_yaml(path), f"{path}:")
