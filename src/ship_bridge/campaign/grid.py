"""A campaign grid (``config/campaigns/*.yaml``) and the cases it expands to, each named by a hash of its inputs.

A grid is the cross product of speeds, sea states (Hs, T0), relative wave headings, seeds,
stabilizer designs and autopilot gains, run on one vessel from one scenario template::

    name: polar_ss5
    scenario: cruise_ss5            # template: vessel, course, controllers' settings
    engine: fast                    # fast (ROS-free loop) or graph (the node graph, bringup)
    duration_s: 300.0
    window_start_s: 100.0           # metrics over [window_start_s, duration_s]
    speeds_kn: [7.0, 15.0, 23.0]
    seas: [{significant_height_m: 3.25, modal_period_s: 9.7}]
    headings_deg: [0, 30, 60, 90, 120, 150, 180]   # wave propagation relative to the bow (90: beam from port)
    seeds: [1, 2, 3]
    designs:
      - {name: none}                               # autopilot only: the reference of every reduction
      - {name: fwlqr, stabilizer: bridge}
      - {name: lqr, stabilizer: bridge, method: lqr}
    gains: [cruise_pod]

A :class:`Case` is one run. Its hash (:func:`case_hash`) is the sha256 of the canonical JSON of its
inputs (:meth:`Case.inputs`, human units rounded to 1e-9 so that degrees -> radians -> degrees is
stable) and :data:`SCHEMA_VERSION`: the same on every run and machine, and the key a resumed campaign
skips by. The stabilizer design enters the hash by its file's content, not only its name, so an edited
design file is a new case.
"""

from __future__ import annotations

import enum
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Optional

from ship_base.config import ConfigError, load, read_yaml, resolve, setting
from ship_base.units import DEG

#: Bump when a case's inputs or metrics change meaning: every hash changes, nothing old is reused.
SCHEMA_VERSION = 1


class Engine(str, enum.Enum):
    """How a case is run (:data:`ship_bridge.campaign.engines.ENGINES`)."""

    FAST = "fast"
    GRAPH = "graph"


EngineName = Literal[tuple(e.value for e in Engine)]  # type: ignore[valid-type]
MethodName = Literal["lqr", "fwlqr"]


@dataclass(frozen=True)
class SeaSpec:
    """One ITTC sea state: significant height [m], modal period [s]."""

    significant_height: float = setting("significant_height_m", lo=0.0, hi=20.0, lo_open=True, expect="a significant wave height in m")
    modal_period: float = setting("modal_period_s", lo=3.0, hi=30.0, expect="a modal period in s")


@dataclass(frozen=True)
class DesignSpec:
    """A stabilizer design of the grid: a design file, optionally with another method; none: autopilot only."""

    name: str = setting("name", expect="a label for the design (polar panels and table)")
    stabilizer: Optional[str] = setting("stabilizer", expect="a design name from config/stabilizer, or null for no stabilizer", default=None)
    method: Optional[MethodName] = setting("method", default=None)

    def __post_init__(self) -> None:
        if self.stabilizer is None and self.method is not None:
            raise ConfigError(f"designs: {self.name!r} has a method ({self.method}) but no stabilizer")
        if self.stabilizer is not None:
            resolve(self.stabilizer, "stabilizer")

    def mapping(self) -> Optional[dict[str, Any]]:
        """The design file's keys with the method override (None without a stabilizer)."""
        if self.stabilizer is None:
            return None
        data = dict(read_yaml(resolve(self.stabilizer, "stabilizer")))
        if self.method is not None:
            data["method"] = self.method
        return data


@dataclass(frozen=True)
class Grid:
    """A campaign grid (module docstring). Angles in radians inside, degrees in YAML."""

    name: str = setting("name", expect="a campaign name")
    scenario: str = setting("scenario", expect="a scenario template from config/scenarios")
    speeds_kn: tuple[float, ...] = setting("speeds_kn", lo=0.0, hi=40.0, expect="ship speeds in kn")
    seas: tuple[SeaSpec, ...] = setting("seas")
    headings: tuple[float, ...] = setting("headings_deg", scale=DEG, lo=0.0, hi=180.0, expect="relative wave headings in deg")
    seeds: tuple[int, ...] = setting("seeds", lo=0, hi=2**63 - 1, expect="non-negative integer seeds")
    designs: tuple[DesignSpec, ...] = setting("designs")
    gains: tuple[str, ...] = setting("gains", expect="autopilot gains names from config/gains")
    engine: EngineName = setting("engine", default=Engine.FAST.value)
    duration: float = setting("duration_s", lo=10.0, hi=3600.0, expect="a run length in s", default=300.0)
    window_start: float = setting("window_start_s", lo=0.0, hi=3600.0, expect="the start of the metrics window in s", default=100.0)

    def __post_init__(self) -> None:
        for key, values in (("speeds_kn", self.speeds_kn), ("seas", self.seas), ("headings_deg", self.headings), ("seeds", self.seeds),
                            ("designs", self.designs), ("gains", self.gains)):
            if not values:
                raise ConfigError(f"{key}: expected at least one value, found an empty list")
            if len(set(values)) != len(values):
                raise ConfigError(f"{key}: expected each value once, found {list(values)}")
        names = [d.name for d in self.designs]
        if len(set(names)) != len(names):
            raise ConfigError(f"designs: expected distinct names, found {names}")
        if self.window_start >= self.duration:
            raise ConfigError(f"window_start_s: expected less than duration_s ({self.duration:g}), found {self.window_start:g}")
        resolve(self.scenario, "scenarios")
        for g in self.gains:
            resolve(g, "gains")

    def cases(self) -> list["Case"]:
        """Every case of the grid, in a fixed order (speeds, seas, headings, seeds, designs, gains)."""
        out = []
        for speed, sea, heading, seed, design, gains in itertools.product(self.speeds_kn, self.seas, self.headings, self.seeds,
                                                                          self.designs, self.gains):
            out.append(Case(campaign=self.name, scenario=self.scenario, engine=self.engine, speed_kn=speed, significant_height=sea.significant_height,
                            modal_period=sea.modal_period, heading=heading, seed=seed, design=design.name, stabilizer=design.mapping(),
                            gains=gains, duration=self.duration, window_start=self.window_start))
        return out


def load_grid(path: str | Path) -> Grid:
    """Load and validate a grid file (a path, or a name in ``config/campaigns``).

    Raises
    ------
    ConfigError
        Unknown or missing key, wrong type, value out of range, empty or repeated axis, unknown
        scenario, gains or design.
    """
    p = resolve(path, "campaigns")
    return load(Grid, read_yaml(p), where=f"{p}:")


def _r(x: float) -> float:
    return round(float(x), 9)


@dataclass(frozen=True)
class Case:
    """One run of a campaign (SI inside: heading [rad], times [s]).

    ``stabilizer`` is the design file's mapping with its overrides (None: autopilot only).
    """

    campaign: str
    scenario: str
    engine: str
    speed_kn: float
    significant_height: float
    modal_period: float
    heading: float
    seed: int
    design: str
    stabilizer: Optional[dict]
    gains: str
    duration: float
    window_start: float

    def inputs(self) -> dict[str, Any]:
        """The case's inputs as flat columns in human units (what the table shows and the hash covers)."""
        return dict(campaign=self.campaign, scenario=self.scenario, engine=self.engine, speed_kn=_r(self.speed_kn),
                    significant_height_m=_r(self.significant_height), modal_period_s=_r(self.modal_period),
                    heading_deg=_r(math.degrees(self.heading)), seed=int(self.seed), design=self.design,
                    stabilizer=None if self.stabilizer is None else json.dumps(self.stabilizer, sort_keys=True),
                    gains=self.gains, duration_s=_r(self.duration), window_start_s=_r(self.window_start))

    @property
    def hash(self) -> str:
        return case_hash(self)


def case_hash(case: Case) -> str:
    """sha256 (hex, 16 characters) of the canonical JSON of the case's inputs and :data:`SCHEMA_VERSION`.

    The campaign's name is left out: the same run in two campaigns is the same case.
    """
    inputs = {k: v for k, v in case.inputs().items() if k != "campaign"}
    text = json.dumps({"schema": SCHEMA_VERSION, **inputs}, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
