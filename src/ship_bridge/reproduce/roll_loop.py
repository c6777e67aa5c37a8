"""The time-domain loop of the roll reproductions: the node's cruise ship stepped with the stabilizer's controller.

The plant is the one the node uses (:class:`ship_sim.cruise.vessel.CruiseShip`, its ``step``), the commands
come from :func:`roll_stabilizer.controller.step`, in a plain Python loop, no ROS. The measures taken on a
run's :class:`Trace` (roll amplitude, RMS, reduction) and the mean and spread over seeds are here too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np

from roll_stabilizer.controller import FwLqrController, step
from roll_stabilizer.statespace import ALPHA, DELTA, DELTA_RATE, PHI, PSI

#: ``mapper(fn, items) -> [fn(item) for item in items]``: how the per-seed (per-speed) runs are carried out.
Mapper = Callable[[Callable, Sequence[Any]], list]


def _serial(fn: Callable, items: Sequence[Any]) -> list:
    """Run the items one after another in this process."""
    return [fn(item) for item in items]


T_END = 400.0  # s, paper


@dataclass(frozen=True)
class Trace:
    """Time histories of one run (SI)."""

    t: np.ndarray
    wave: np.ndarray
    roll: np.ndarray
    yaw: np.ndarray
    fin: np.ndarray
    pod: np.ndarray
    pod_rate: np.ndarray


def _vessel_data(pod_natural_frequency: Optional[float], overrides: Optional[Mapping[str, Any]] = None) -> tuple[dict[str, Any], str]:
    from ship_sim.vessel import read_vessel_file

    path, _, _, data = read_vessel_file("cruise_ship")
    for block, values in (overrides or {}).items():  # {"pods": {"kt_coefficients": [...]}, "speed_kn": 7.0, ...}
        data[block] = {**data[block], **values} if isinstance(values, Mapping) else values
    if pod_natural_frequency is not None:
        data["pods"] = {**data["pods"], "natural_frequency_rad_s": float(pod_natural_frequency)}
    return data, str(path)


def build_ship(speed_kn: float, waves: Any, seed: int, pod_natural_frequency: Optional[float] = None,
               overrides: Optional[Mapping[str, Any]] = None):
    """The node's cruise ship at ``speed_kn`` [kn] in ``waves`` (a ``WavesConfig``).

    Optionally with another pod omega_d [rad/s], or ``overrides`` of the vessel file's blocks
    (``{"roll_damping": {"bilge_keel_length_m": 90.0}}``: a sensitivity run).
    """
    from ship_base.config import load
    from ship_sim.cruise.params import CruiseShipParams
    from ship_sim.cruise.vessel import build_cruise_ship

    data, where = _vessel_data(pod_natural_frequency, overrides)
    return build_cruise_ship(load(CruiseShipParams, {**data, "speed_kn": speed_kn}, where), seed, waves)


def simulate(ship, controller: Optional[FwLqrController], switch_on: float, t_end: float = T_END, hold_heading: bool = True) -> Trace:
    """Run ``ship`` for ``t_end`` s with the stabilizer switched on at ``switch_on`` s.

    With ``hold_heading`` the stabilizer regulates psi relative to the heading at switch-on (the
    course the ship is on then, as an autopilot setpoint would be) rather than to the initial 0.
    """
    dt = ship.sample_period
    n = int(round(t_end / dt))
    t = np.arange(n) * dt
    out = np.empty((n, 6))
    x = ship.initial_state()
    xi = None if controller is None else controller.initial_state()
    psi_ref = 0.0
    on = False
    for k in range(n):
        if controller is None:
            u = np.zeros(2)
        else:
            if not on and t[k] >= switch_on:
                on = True
                psi_ref = x[PSI] if hold_heading else 0.0
            xs = np.array(x[:8], dtype=float)
            xs[PSI] -= psi_ref
            u, xi = step(controller, xi, xs, dt, active=on)
        out[k] = (ship.wave_elevation(t[k]), x[PHI], x[PSI], x[ALPHA], x[DELTA], x[DELTA_RATE])
        x = ship.step(t[k], x, u)
    return Trace(t=t, wave=out[:, 0], roll=out[:, 1], yaw=out[:, 2], fin=out[:, 3], pod=out[:, 4], pod_rate=out[:, 5])


def amplitude(trace: Trace, window: tuple[float, float]) -> float:
    """Half the peak-to-peak roll in ``window`` [rad]."""
    sel = (trace.t >= window[0]) & (trace.t < window[1])
    return 0.5 * float(np.ptp(trace.roll[sel]))


def rms(trace: Trace, window: tuple[float, float]) -> float:
    """Roll RMS in ``window`` [rad]."""
    sel = (trace.t >= window[0]) & (trace.t < window[1])
    return float(np.sqrt(np.mean(trace.roll[sel] ** 2)))


def reduction(controlled: float, reference: float) -> float:
    """Reduction in percent: ``100 (1 - controlled / reference)``; negative when control makes it worse."""
    return 100.0 * (1.0 - controlled / reference)


def mean_sd(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for a single value) of per-seed results."""
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0

