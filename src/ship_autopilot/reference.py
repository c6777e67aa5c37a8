"""Course-change reference model with a rate-of-turn limit (beyond paper 1: its stated future work).

Paper 1's PD (eq. 4) steps the setpoint: a large course change saturates the rudder for a long
time and the heading overshoots (its Fig. 4, 0.2 deg at a 50 deg change). Commercial autopilots
instead turn the setpoint at a limited rate of turn (IMO/ISO 11674 heading control: a settable
rate of turn, typically 5-500 deg/min) and feed the reference rate forward. This is the
"anti-windup" for a PD without integrator: the error stays small, so the rudder stays off its
limit and the loop stays linear.

The model is first order with a rate limit (Fossen 2011, *Handbook of Marine Craft Hydrodynamics
and Motion Control*, sec. 10.2.1, "velocity saturation" of a reference model)::

    psi_d' = clip((psi_r - psi_d) / T_ref, -r_max, r_max)

It has a closed form: a ramp at ``r_max`` until the remaining change is ``r_max T_ref``, then an
exponential approach with time constant ``T_ref`` (the rate is continuous at the switch). The PD
then tracks it with rate feed-forward, ``delta* = -Kp (psi - psi_d) - Kd (psi_dot - psi_d')``.

An optional acceleration limit ``a_max`` makes the rate itself a ramp (Fossen 2011, sec. 10.2.1,
a reference model with velocity *and* acceleration saturation): the rate the first-order model asks
for is reached at most ``a_max`` per second, and never exceeds ``sqrt(2 a_max |psi_r - psi_d|)``,
the rate from which it can still stop on the new course. Without it the feed-forward steps at the
start of a turn (``Kd r_max``, 20 deg of pod on the cruise ship), which rings the roll resonance.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ship_base.config import setting

from ship_base.units import DEG

DEG_PER_MIN = DEG / 60.0


@dataclass(frozen=True)
class TurnRateReference:
    """Rate-limited first-order course reference.

    Attributes
    ----------
    max_rate : float
        Rate-of-turn limit r_max [rad/s] (YAML ``max_rate_deg_min``, 5..500 deg/min).
    time_constant : float
        Time constant T_ref of the final approach [s].
    max_accel : float or None
        Limit of the reference's rate of change a_max [rad/s^2] (YAML ``max_accel_deg_s2``); None: the
        rate may step.
    """

    max_rate: float = setting("max_rate_deg_min", scale=DEG_PER_MIN, lo=5.0, hi=500.0, expect="a rate of turn in deg/min (5..500)")
    time_constant: float = setting("time_constant_s", lo=0.0, hi=1000.0, lo_open=True, expect="a positive time constant in s", default=20.0)
    max_accel: Optional[float] = setting("max_accel_deg_s2", scale=DEG, lo=0.0, hi=10.0, lo_open=True,
                                         expect="an angular acceleration in deg/s^2", default=None)

    def __post_init__(self) -> None:
        if not (5.0 * DEG_PER_MIN * (1 - 1e-9) <= self.max_rate <= 500.0 * DEG_PER_MIN * (1 + 1e-9)):
            raise ValueError(f"max_rate must be 5..500 deg/min, found {self.max_rate / DEG_PER_MIN:g} deg/min")
        if not self.time_constant > 0.0:
            raise ValueError(f"time_constant must be positive, found {self.time_constant!r} s")


def reference_trajectory(ref: TurnRateReference, start: float | np.ndarray, target: float | np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reference heading psi_d(t) and rate psi_d'(t) for a course change commanded at t = 0.

    Parameters
    ----------
    ref : TurnRateReference
    start, target : float or ndarray of shape S
        Heading at t = 0 and the new course [rad] (the change is taken as given, not wrapped).
    t : ndarray, shape (n,)
        Times since the change [s], ``>= 0``; uniform from 0 when ``ref.max_accel`` is set (the
        acceleration-limited model has no closed form and is stepped as the autopilot steps it).

    Returns
    -------
    psi_d, r_d : ndarray, shape S + (n,)
        [rad], [rad/s].
    """
    start = np.asarray(start, dtype=float)[..., None]
    target = np.asarray(target, dtype=float)[..., None]
    t = np.asarray(t, dtype=float)
    if np.any(t < 0):
        raise ValueError("reference times must be >= 0 (measured from the course change)")
    if ref.max_accel is not None:
        return _stepped_trajectory(ref, start[..., 0], target[..., 0], t)
    e0 = target - start
    sign = np.sign(e0)
    knee = ref.max_rate * ref.time_constant  # remaining change at which the ramp ends
    t_sw = np.maximum(np.abs(e0) - knee, 0.0) / ref.max_rate
    e_sw = np.minimum(np.abs(e0), knee)  # |error| at the end of the ramp
    ramp = t < t_sw
    remaining = np.where(ramp, np.abs(e0) - ref.max_rate * t, e_sw * np.exp(-(t - t_sw) / ref.time_constant))
    rate = np.where(ramp, ref.max_rate, remaining / ref.time_constant)
    return target - sign * remaining, sign * rate


def _stepped_trajectory(ref: TurnRateReference, start: np.ndarray, target: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    if t.size and (t[0] != 0.0 or (t.size > 1 and not np.allclose(np.diff(t), dt))):
        raise ValueError("an acceleration-limited reference is stepped: expected uniform times from 0")
    psi, rate = np.broadcast_arrays(np.array(start, dtype=float), np.zeros_like(target, dtype=float))
    psi, rate = psi.copy(), rate.copy()
    out_psi = np.empty(psi.shape + (t.size,))
    out_rate = np.empty_like(out_psi)
    for k in range(t.size):
        out_psi[..., k], out_rate[..., k] = psi, rate
        psi, rate = reference_step(ref, psi, target, dt, rate)
    return out_psi, out_rate


def reference_step(ref: TurnRateReference, psi_d: np.ndarray, target: np.ndarray, dt: float,
                   rate: np.ndarray | float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """One period of the reference model from any state (for a node running it live).

    Without an acceleration limit, exact for the held target: the unsaturated decay
    ``exp(-dt / T_ref)``, with the step clipped to ``r_max dt``; returns the new psi_d [rad] and the
    mean rate over the period [rad/s] (``rate`` is not used). With one, the rate the first-order
    model asks for, limited to ``r_max`` and to the stopping rate ``sqrt(2 a_max |error|)``, is
    approached by at most ``a_max dt``; the heading advances by the mean of the old and new rates,
    and stops on the target rather than cross it. Returns the new psi_d and the new rate.
    """
    psi_d = np.asarray(psi_d, dtype=float)
    error = np.asarray(target, dtype=float) - psi_d
    step = np.clip(error * -np.expm1(-dt / ref.time_constant), -ref.max_rate * dt, ref.max_rate * dt)
    if ref.max_accel is None:
        return psi_d + step, step / dt
    a = ref.max_accel
    rate = np.asarray(rate, dtype=float)
    want = np.sign(step) * np.minimum(np.abs(step) / dt, np.sqrt(2.0 * a * np.abs(error)))
    new_rate = rate + np.clip(want - rate, -a * dt, a * dt)
    new_psi = psi_d + 0.5 * (rate + new_rate) * dt
    crossed = np.sign(np.asarray(target) - new_psi) * np.sign(error) < 0  # would pass the new course: stop on it
    return np.where(crossed, target, new_psi), np.where(crossed, 0.0, new_rate)
