"""Stabilizer configuration (``config/stabilizer/*.yaml``) as validated frozen dataclasses.

Degrees appear only in YAML keys ending ``_deg``; every field is SI. Choices are Enums
(:class:`DesignMethod`, :class:`roll_stabilizer.statespace.Actuator`) whose values are the YAML words.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, Optional

import numpy as np

from roll_stabilizer.fwlqr import SecondOrderWeight
from roll_stabilizer.statespace import INPUT_ORDER, STATE_NAMES, Actuator
from ship_base.config import ConfigError, load_file, resolve, setting
from ship_base.units import DEG


class DesignMethod(str, enum.Enum):
    """How the gain is designed: plain LQR (eqs. 20-23) or frequency-weighted LQR (eqs. 28-43)."""

    LQR = "lqr"
    FWLQR = "fwlqr"


# Literal types built from the Enums so the YAML words live in one place.
_MethodName = Literal[tuple(m.value for m in DesignMethod)]  # type: ignore[valid-type]
_ActuatorName = Literal[tuple(a.value for a in Actuator)]  # type: ignore[valid-type]


@dataclass(frozen=True)
class StateWeights:
    """Diagonal of the LQR state weight Q (eq. 20), one entry per state of eq. 17.

    Units: 1/(unit of the state)^2, i.e. per (m/s)^2 for v, per (rad/s)^2 for p, r, delta' and per
    rad^2 for phi, psi, alpha, delta.
    """

    v: float = setting("v", lo=0.0, expect="a non-negative weight on sway velocity", default=0.0)
    p: float = setting("p", lo=0.0, expect="a non-negative weight on roll rate", default=0.0)
    r: float = setting("r", lo=0.0, expect="a non-negative weight on yaw rate", default=0.0)
    phi: float = setting("phi", lo=0.0, expect="a non-negative weight on roll angle", default=0.0)
    psi: float = setting("psi", lo=0.0, expect="a non-negative weight on heading", default=0.0)
    alpha: float = setting("alpha", lo=0.0, expect="a non-negative weight on fin angle", default=0.0)
    delta_rate: float = setting("delta_rate", lo=0.0, expect="a non-negative weight on pod rate", default=0.0)
    delta: float = setting("delta", lo=0.0, expect="a non-negative weight on pod angle", default=0.0)

    def matrix(self) -> np.ndarray:
        """Q = diag(...) in the state order of eq. 17."""
        return np.diag([getattr(self, name) for name in STATE_NAMES])


@dataclass(frozen=True)
class InputWeights:
    """Diagonal of the LQR input weight R (eq. 20) [1/rad^2]; only the selected actuators' entries are used."""

    fin: float = setting("fin", lo=0.0, lo_open=True, expect="a positive weight on the fin command", default=1.0)
    pod: float = setting("pod", lo=0.0, lo_open=True, expect="a positive weight on the pod command", default=1.0)

    def matrix(self, actuators: tuple[Actuator, ...]) -> np.ndarray:
        return np.diag([getattr(self, a.value) for a in actuators])


@dataclass(frozen=True)
class LqrConfig:
    """Weights of the plain LQR design."""

    q: StateWeights = setting("q")
    r: InputWeights = setting("r")


@dataclass(frozen=True)
class RollWeightConfig:
    """The roll weight w11(s) of eq. 32, either by explicit coefficients or by its peak.

    Attributes
    ----------
    peak_frequency : float or None
        Where |w11| peaks [rad/s]; None puts the peak at the design (nominal-plant) frequency.
    peak_gain : float
        |w11| at the peak [-].
    floor_gain : float
        |w11| at DC and at high frequency [-].
    damping : float
        Denominator damping ratio [-]; sets the width of the peak.
    coefficients : tuple of float or None
        ``(d1, d2, d3, n2, n3)``; when given, overrides the peak description.
    """

    peak_frequency: Optional[float] = setting("peak_frequency_rad_s", lo=0.0, hi=20.0, lo_open=True, expect="a peak frequency in rad/s or null", default=None)
    peak_gain: float = setting("peak_gain", lo=0.0, hi=1e6, lo_open=True, expect="a positive peak gain", default=10.0)
    floor_gain: float = setting("floor_gain", lo=0.0, hi=1e6, lo_open=True, expect="a positive floor gain", default=1.0)
    damping: float = setting("damping", lo=0.0, hi=10.0, lo_open=True, expect="a positive damping ratio", default=0.3)
    coefficients: Optional[tuple[float, ...]] = setting("coefficients", expect="five numbers d1, d2, d3, n2, n3", default=None)

    def __post_init__(self) -> None:
        if self.coefficients is not None:
            if len(self.coefficients) != 5:
                raise ConfigError(f"coefficients: expected five numbers d1, d2, d3, n2, n3, found {len(self.coefficients)}")
            try:
                SecondOrderWeight(*self.coefficients)
            except ValueError as exc:
                raise ConfigError(f"coefficients: {exc}") from None

    def weight(self, design_frequency: float) -> SecondOrderWeight:
        """The w11 this describes; a peak at ``design_frequency`` [rad/s] when no peak frequency is set."""
        if self.coefficients is not None:
            return SecondOrderWeight(*self.coefficients)
        omega = design_frequency if self.peak_frequency is None else self.peak_frequency
        return SecondOrderWeight.peak(omega, self.peak_gain, self.floor_gain, self.damping)


@dataclass(frozen=True)
class FwLqrConfig:
    """Weights of the frequency-weighted design: W1 = diag(w11, heading_weight), W2 = rho (eqs. 30-32; paper: heading weight 1)."""

    rho: float = setting("rho", lo=0.0, hi=1e6, lo_open=True, expect="a positive input weight rho", default=0.1)
    heading_weight: float = setting("heading_weight", lo=0.0, hi=1e6, lo_open=True, expect="a positive weight on psi (paper: 1)", default=1.0)
    roll_weight: RollWeightConfig = setting("roll_weight", default=RollWeightConfig())


@dataclass(frozen=True)
class NominalSearchConfig:
    """Frequency grid of the nominal-plant search (eq. 27) [rad/s]; the paper's 0.1..1.98 step 0.04."""

    omega_min: float = setting("omega_min_rad_s", lo=0.0, hi=20.0, lo_open=True, expect="a frequency in rad/s", default=0.1)
    omega_max: float = setting("omega_max_rad_s", lo=0.0, hi=20.0, lo_open=True, expect="a frequency in rad/s", default=1.98)
    omega_step: float = setting("omega_step_rad_s", lo=0.0, hi=20.0, lo_open=True, expect="a frequency step in rad/s", default=0.04)

    def __post_init__(self) -> None:
        if self.omega_max < self.omega_min:
            raise ConfigError(f"omega_max_rad_s ({self.omega_max}) must be >= omega_min_rad_s ({self.omega_min})")


@dataclass(frozen=True)
class StabilizerConfig:
    """Everything the roll stabilizer's design and run-time need.

    Attributes
    ----------
    method : DesignMethod
        ``lqr`` or ``fwlqr`` (YAML word; stored as the Enum).
    actuators : tuple of Actuator
        ``[fin]``, ``[pod]`` or ``[fin, pod]``: which columns of B the design uses.
    design_frequency : float or None
        Plant frequency [rad/s] for the design; None searches the nominal plant (eq. 27).
    nominal_search : NominalSearchConfig
    lqr : LqrConfig
    fwlqr : FwLqrConfig
    switch_on_time : float
        Time the stabilizer starts commanding [s] (paper: 200 s).
    fin_limit, pod_limit : float
        Command saturations [rad] (YAML in deg; paper: 20 and 5 deg).
    """

    method: _MethodName = setting("method", expect="the design method")
    actuators: tuple[_ActuatorName, ...] = setting("actuators", expect="a list of actuators")
    design_frequency: Optional[float] = setting("design_frequency_rad_s", lo=0.0, hi=20.0, lo_open=True, expect="a frequency in rad/s or null", default=None)
    nominal_search: NominalSearchConfig = setting("nominal_search", default=NominalSearchConfig())
    lqr: Optional[LqrConfig] = setting("lqr", default=None)
    fwlqr: FwLqrConfig = setting("fwlqr", default=FwLqrConfig())
    switch_on_time: float = setting("switch_on_time_s", lo=0.0, hi=1e6, expect="a switch-on time in s", default=200.0)
    fin_limit: float = setting("fin_limit_deg", scale=DEG, lo=0.0, hi=90.0, lo_open=True, expect="a fin angle limit in deg", default=20.0 * DEG)
    pod_limit: float = setting("pod_limit_deg", scale=DEG, lo=0.0, hi=90.0, lo_open=True, expect="a pod angle limit in deg", default=5.0 * DEG)

    def __post_init__(self) -> None:
        try:
            method = DesignMethod(self.method)
            actuators = tuple(Actuator(a) for a in self.actuators)
        except ValueError as exc:
            raise ConfigError(f"{exc}; expected method in {[m.value for m in DesignMethod]}, actuators in {[a.value for a in Actuator]}") from None
        if not actuators:
            raise ConfigError("actuators: expected at least one of fin, pod, found an empty list")
        if len(set(actuators)) != len(actuators):
            raise ConfigError(f"actuators: each actuator at most once, found {list(self.actuators)}")
        if method is DesignMethod.LQR and self.lqr is None:
            raise ConfigError("lqr: missing; method lqr needs lqr.q and lqr.r weights")
        object.__setattr__(self, "method", method)
        object.__setattr__(self, "actuators", actuators)

    @property
    def limits(self) -> np.ndarray:
        """Saturations of ``u = [alpha_c, delta_c]`` [rad]."""
        limit = {Actuator.FIN: self.fin_limit, Actuator.POD: self.pod_limit}
        return np.array([limit[a] for a in INPUT_ORDER])


def load_stabilizer_config(name_or_path: str | Path = "default") -> StabilizerConfig:
    """Load ``config/stabilizer/<name>.yaml`` (or a path).

    Raises
    ------
    ConfigError
        Unknown name, missing file, unknown key, wrong type or value out of range.
    """
    return load_file(StabilizerConfig, resolve(name_or_path, "stabilizer"))
