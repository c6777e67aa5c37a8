"""Fin stabilisers (paper 2, eqs. 5-10 and Table 1).

A pair of fins, starboard and port, deflected antisymmetrically by ``alpha``. Each fin's span is
tilted down outboard by ``tilt`` (beta, Table 1: 15 deg), so its lift ``L`` (eq. 5) has a vertical
part that rolls the ship and a horizontal part ``L sin(beta)`` that both fins add in sway:

    Y_F = -2 L sin(beta)                    (eq. 7)
    K_F =  2 L r_f                          (eq. 8), r_f = y_f cos(beta) + z_f sin(beta)
    N_F =  x_f Y_F                          (eq. 9; the paper writes +2 x_f L sin(beta) with x_f aft)

with ``(x_f, y_f, z_f)`` the starboard fin's centre of pressure (NED, origin amidships at the
waterline) and positive ``alpha`` pushing the starboard fin down (a positive, starboard-down roll
moment). Lift ``L = 1/2 rho C_L(alpha) U^2 A_f`` with the inflow speed ``V_f = U`` (the ship's speed),
``C_L = C_L_alpha * alpha`` and ``C_L_alpha`` from Whicker & Fehlner (1958) for a low-aspect-ratio
foil (as used for rudders and fins in Fossen 2021, Handbook, ch. 9; NACA 0015 sections, no stall below the 20 deg limit)::

    C_L_alpha = 1.8 pi AR / (1.8 + cos(Lambda) sqrt(AR^2 / cos(Lambda)^4 + 4))    [1/rad]

The fin servo is the first-order lag of eq. 10, ``alpha_dot = (alpha_c - alpha) / T_c``, with the
command clipped to the saturation angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ship_base.config import ConfigError, setting

from ship_base.units import DEG


@dataclass(frozen=True)
class FinParams:
    """Fin stabiliser particulars (YAML block ``fins``; Table 1 of paper 2).

    Attributes
    ----------
    area : float
        Area of one fin A_f [m^2].
    aspect_ratio : float
        Effective aspect ratio AR [-].
    tilt : float
        Tilt angle beta of the fin span below the horizontal [rad].
    time_constant : float
        Servo time constant T_c of eq. 10 [s].
    angle_limit : float
        Saturation of the fin angle (and command) [rad].
    x, y, z : float
        Centre of pressure of the starboard fin (NED, origin amidships at the waterline) [m].
    sweep : float
        Quarter-chord sweep Lambda [rad] (0: unswept).
    taper_ratio : float
        Tip/root chord (Table 1: 0.45; recorded, it does not enter Whicker & Fehlner's slope).
    """

    area: float = setting("area_m2", lo=0.0, hi=50.0, lo_open=True, expect="a positive fin area in m^2")
    aspect_ratio: float = setting("aspect_ratio", lo=0.0, hi=10.0, lo_open=True, expect="a positive aspect ratio")
    tilt: float = setting("tilt_deg", scale=DEG, lo=0.0, hi=60.0, expect="a tilt angle in deg")
    time_constant: float = setting("time_constant_s", lo=0.0, hi=10.0, lo_open=True, expect="a positive time constant in s")
    angle_limit: float = setting("angle_limit_deg", scale=DEG, lo=0.0, hi=40.0, lo_open=True, expect="a fin angle limit in deg")
    x: float = setting("x_m", lo=-200.0, hi=200.0, expect="a longitudinal position in m (positive forward)")
    y: float = setting("y_m", lo=0.0, hi=40.0, lo_open=True, expect="a lateral position of the starboard fin in m")
    z: float = setting("z_m", lo=0.0, hi=30.0, expect="a depth below the waterline in m")
    sweep: float = setting("sweep_deg", scale=DEG, lo=0.0, hi=60.0, expect="a sweep angle in deg", default=0.0)
    taper_ratio: float = setting("taper_ratio", lo=0.0, hi=1.0, lo_open=True, expect="a taper ratio in (0, 1]", default=1.0)

    def __post_init__(self) -> None:
        if not self.area > 0.0:
            raise ConfigError(f"area_m2: expected a positive fin area, found {self.area!r}")
        if not self.time_constant > 0.0:
            raise ConfigError(f"time_constant_s: expected a positive fin time constant, found {self.time_constant!r}")

    @property
    def lift_slope(self) -> float:
        """C_L_alpha [1/rad], Whicker & Fehlner (1958)."""
        ar, c = self.aspect_ratio, math.cos(self.sweep)
        return 1.8 * math.pi * ar / (1.8 + c * math.sqrt(ar**2 / c**4 + 4.0))

    @property
    def roll_arm(self) -> float:
        """r_f = y_f cos(beta) + z_f sin(beta): roll moment arm of the lift about the origin [m]."""
        return self.y * math.cos(self.tilt) + self.z * math.sin(self.tilt)

    @property
    def span(self) -> float:
        """Span of one fin, sqrt(A_f AR) [m]."""
        return math.sqrt(self.area * self.aspect_ratio)


def lift(alpha: np.ndarray, speed: float, p: FinParams, rho: float) -> np.ndarray:
    """Lift of one fin, eq. 5, ``L = 1/2 rho C_L_alpha alpha U^2 A_f`` [N]."""
    return 0.5 * rho * p.lift_slope * np.asarray(alpha) * speed**2 * p.area


def forces(alpha: np.ndarray, speed: float, p: FinParams, rho: float) -> np.ndarray:
    """``(Y_F, K_F, N_F)`` of the fin pair, eqs. 7-9, shape ``alpha.shape + (3,)`` [N, N m, N m]."""
    lf = lift(alpha, speed, p, rho)
    y = -2.0 * lf * math.sin(p.tilt)
    return np.stack([y, 2.0 * lf * p.roll_arm, p.x * y], axis=-1)


def force_derivative(speed: float, p: FinParams, rho: float) -> np.ndarray:
    """d(Y_F, K_F, N_F)/d alpha at alpha = 0 (the forces are linear in alpha) [N/rad, N m/rad]."""
    return forces(np.float64(1.0), speed, p, rho)


def rate(alpha: np.ndarray, alpha_c: np.ndarray, p: FinParams) -> np.ndarray:
    """Eq. 10, ``alpha_dot = (alpha_c - alpha) / T_c`` with ``alpha_c`` clipped to the limit [rad/s]."""
    return (np.clip(alpha_c, -p.angle_limit, p.angle_limit) - alpha) / p.time_constant


def step_response(t: np.ndarray, alpha0: float, alpha_c: float, p: FinParams) -> np.ndarray:
    """Analytic response of eq. 10 to a step from ``alpha0`` to the (clipped) command [rad]."""
    target = float(np.clip(alpha_c, -p.angle_limit, p.angle_limit))
    return target + (alpha0 - target) * np.exp(-np.asarray(t) / p.time_constant)
