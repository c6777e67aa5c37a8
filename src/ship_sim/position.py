"""Plane kinematics of the ship's position: body velocities and an ocean current to north/east rates.

The horizontal part of Fossen's 3-DOF kinematics (Fossen 2021, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, 2nd ed., ch. 2 "Kinematics": the rotation of body-fixed
velocities to NED in the horizontal plane) with an irrotational, constant ocean current added to
the velocity through the water (the book's treatment of ocean currents among the environmental
forces: the ship's velocity over ground is its velocity relative to the water plus the current's)::

    north' = u cos(psi) - v sin(psi) + V_c cos(beta_c)
    east'  = u sin(psi) + v cos(psi) + V_c sin(beta_c)

NED: x north, y east, heading psi clockwise from north; surge u forward, sway v positive to
starboard, both relative to the water (the cruise ship and the ore carrier have a constant forward
speed U; the ore carrier's Nomoto model has no sway, v = 0). :func:`position_rate` works
element-wise on arrays, and :func:`derivatives` has the ``f(t, x, u, params)`` form of
:mod:`ship_sim.integrate`.

**In the plant**, position is an output of the motion, not a state of the dynamics: a uniform
current moves the water and the ship with it and changes no hydrodynamic force (the models are
written in velocities relative to the water), so the vessel models stay as they are and the plant
advances north and east after each control period with :func:`step_position`, the trapezoidal rule
on the rates at the period's two ends (second order: at the cruise ship's 20 deg/min the heading
moves 0.6 mrad in a 0.1 s period, and the rule's error per period is of order U h (r h)^2 / 12,
under a micrometre).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ship_base.config import setting
from ship_base.units import DEG, KNOT


@dataclass(frozen=True)
class Current:
    """A constant ocean current.

    Attributes
    ----------
    speed : float
        V_c [m/s], ``>= 0`` (YAML ``speed_kn``).
    direction : float
        beta_c [rad], the direction the current sets *towards* (NED, clockwise from north; a
        current setting east has ``direction = pi/2``). YAML ``direction_deg``.
    """

    speed: float = setting("speed_kn", scale=KNOT, lo=0.0, hi=20.0, expect="a current speed in kn", default=0.0)
    direction: float = setting("direction_deg", scale=DEG, lo=-360.0, hi=360.0,
                               expect="the direction the current sets towards, in deg", default=0.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed) and self.speed >= 0.0):
            raise ValueError(f"current speed must be a finite speed >= 0 m/s, found {self.speed!r}")
        if not math.isfinite(self.direction):
            raise ValueError(f"current direction must be a finite angle in rad, found {self.direction!r}")

    @property
    def velocity(self) -> tuple[float, float]:
        """(north, east) velocity of the water [m/s]."""
        return self.speed * math.cos(self.direction), self.speed * math.sin(self.direction)


NO_CURRENT = Current()


def position_rate(psi, u, v, current: Current = NO_CURRENT):
    """North and east rates of the ship's position (see the module docstring).

    Parameters
    ----------
    psi : float or ndarray
        Heading [rad], clockwise from north.
    u, v : float or ndarray
        Surge and sway velocity through the water [m/s]; v positive to starboard.
    current : Current

    Returns
    -------
    north_dot, east_dot : float or ndarray
        [m/s], broadcast over the inputs.
    """
    c, s = np.cos(psi), np.sin(psi)
    cn, ce = current.velocity
    return u * c - v * s + cn, u * s + v * c + ce


def derivatives(t: float, x: np.ndarray, u: tuple, current: Current) -> np.ndarray:
    """``xdot = f(t, x, u, params)`` of the position alone, for :func:`ship_sim.integrate.rk4_step`.

    Parameters
    ----------
    t : float
        Time [s] (unused: the current is constant).
    x : ndarray, shape (..., 2)
        (north, east) [m].
    u : tuple
        ``(psi, surge, sway)`` held over the step [rad, m/s, m/s]. A plant whose heading is a state
        calls :func:`position_rate` from its own derivatives instead, with the heading of each stage.
    current : Current

    Returns
    -------
    ndarray, shape (..., 2)
    """
    psi, surge, sway = u
    north_dot, east_dot = position_rate(psi, surge, sway, current)
    out = np.empty_like(np.asarray(x, dtype=float))
    out[..., 0] = north_dot
    out[..., 1] = east_dot
    return out


def course_speed_over_ground(psi, u, v, current: Current = NO_CURRENT):
    """Course and speed over ground: the direction and length of :func:`position_rate`.

    Parameters
    ----------
    psi, u, v, current
        As for :func:`position_rate`.

    Returns
    -------
    cog : float or ndarray
        Course over ground [rad, 0..2 pi), clockwise from north (0 when the ship does not move
        over ground: atan2(0, 0)).
    sog : float or ndarray
        Speed over ground [m/s].
    """
    north_dot, east_dot = position_rate(psi, u, v, current)
    return np.arctan2(east_dot, north_dot) % (2.0 * np.pi), np.hypot(north_dot, east_dot)


def step_position(north_east: np.ndarray, start: tuple[float, float], end: tuple[float, float], surge: float, dt: float,
                  current: Current = NO_CURRENT) -> np.ndarray:
    """Position after one control period, the trapezoidal rule on :func:`position_rate`.

    Parameters
    ----------
    north_east : ndarray, shape (2,)
        (north, east) at the period's start [m].
    start, end : tuple of float
        ``(psi, v)``, heading [rad] and sway velocity [m/s], at the period's start and end.
    surge : float
        Surge velocity through the water u [m/s], constant over the period.
    dt : float
        Period [s].
    current : Current

    Returns
    -------
    ndarray, shape (2,)
        (north, east) at the period's end [m].
    """
    n0, e0 = position_rate(start[0], surge, start[1], current)
    n1, e1 = position_rate(end[0], surge, end[1], current)
    return np.asarray(north_east, dtype=float) + 0.5 * dt * np.array([n0 + n1, e0 + e1])
