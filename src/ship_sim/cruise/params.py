"""The cruise ship's parameters (``config/vessels/cruise_ship.yaml``) and its sea, loadable without the hydrodynamic model.

Reading the particulars a controller or bringup needs (pod limit, control period, speed, length)
costs a YAML load and these dataclasses; building the model (:func:`ship_sim.cruise.model.build_model`:
BEM database, fluid-memory fit) is for the process that integrates it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from ship_base.config import CONFIG_DIR, ConfigError, setting
from ship_base.units import DEG, KNOT
from ship_sim.cruise import fins, pods
from ship_sim.cruise.damping import RollDampingParams
from ship_sim.cruise.hull import HullParams


@dataclass(frozen=True)
class CruiseShipParams:
    """Parameters of the cruise ship (``config/vessels/cruise_ship.yaml``).

    Attributes
    ----------
    hull : HullParams
    roll_damping : RollDampingParams
    fins : FinParams
    pods : PodParams
    speed : float
        Forward speed U [m/s] (YAML in knots; the paper uses 23 and 7 kn).
    hydro_database : str
        Database file, relative to ``config/hydro`` or absolute.
    memory_tolerance : float
        Target relative error of the fluid-memory fit.
    sample_period : float
        Control period [s].
    substeps : int
        RK4 sub-steps per control period.
    """

    hull: HullParams = setting("hull")
    roll_damping: RollDampingParams = setting("roll_damping")
    fins: fins.FinParams = setting("fins")
    pods: pods.PodParams = setting("pods")
    speed: float = setting("speed_kn", scale=KNOT, lo=0.0, hi=35.0, expect="a forward speed in knots")
    hydro_database: str = setting("hydro_database", expect="a database file name in config/hydro")
    memory_tolerance: float = setting("memory_fit_tolerance", lo=0.001, hi=0.2, expect="a relative fit tolerance", default=0.02)
    sample_period: float = setting("sample_period_s", lo=0.001, hi=1.0, expect="a control period in s", default=0.1)
    substeps: int = setting("substeps", lo=1, hi=100, expect="a number of RK4 sub-steps", default=2)

    @property
    def database_path(self) -> Path:
        p = Path(self.hydro_database)
        return p if p.is_absolute() else CONFIG_DIR / "hydro" / p


#: Joints of the cruise ship's ``/ship/state``, its actuators (the order of ``u``) and the one the autopilot steers with.
JOINT_NAMES = ("sway", "roll", "yaw", "fin", "pod")
COMMAND_NAMES = ("fin", "pod")
STEERING_JOINT = "pod"


WaveKind = Literal["none", "regular", "irregular"]


@dataclass(frozen=True)
class WavesConfig:
    """Scenario wave settings (YAML block ``waves`` of a scenario).

    Attributes
    ----------
    kind : {"none", "regular", "irregular"}
    amplitude : float
        Regular wave amplitude [m].
    frequency : float
        Regular wave (absolute) frequency [rad/s].
    significant_height : float
        H_s of the ITTC spectrum [m] (sea state 5: 3.25 m).
    modal_period : float
        Modal (peak) period T_0 of the ITTC spectrum [s] (sea state 5: 9.7 s).
    direction : float
        Propagation direction relative to the bow, clockwise [rad] (90 deg: beam sea from port).
    components : int
        Harmonics of the irregular sea.
    """

    kind: WaveKind = setting("kind", expect="one of none, regular, irregular", default="irregular")
    amplitude: float = setting("amplitude_m", lo=0.0, hi=10.0, expect="a wave amplitude in m", default=1.0)
    frequency: float = setting("frequency_rad_s", lo=0.0, hi=10.0, lo_open=True, expect="a wave frequency in rad/s", default=0.3)
    significant_height: float = setting("significant_height_m", lo=0.0, hi=20.0, expect="a significant wave height in m", default=3.25)
    modal_period: float = setting("modal_period_s", lo=1.0, hi=30.0, expect="a modal period in s", default=9.7)
    direction: float = setting("direction_deg", scale=DEG, lo=0.0, hi=180.0, expect="a relative wave direction in deg", default=90.0 * DEG)
    components: int = setting("components", lo=1, hi=5000, expect="a number of wave components", default=400)

    def __post_init__(self) -> None:
        if self.kind not in ("none", "regular", "irregular"):
            raise ConfigError(f"kind: expected one of none, regular, irregular, found {self.kind!r}")
