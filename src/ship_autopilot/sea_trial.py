"""A sea trial of the autopilot's core with an autotune, ROS-free: the ship, the core and the next course change.

:func:`sea_trial` sails an :class:`ship_sim.ore_carrier.OreCarrier` with
:class:`ship_autopilot.core.AutopilotCore` (and its :class:`ship_autopilot.autotune.Autotune`), then
the course change the tuner measures, and judges it by paper 1's constraints (eqs. 7-9,
:func:`constraints_met`). ``scripts/autotune.py`` and the tests run it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ship_autopilot.autotune import Autotune, AutotuneResult
from ship_autopilot.pd import PDGains
from ship_autopilot.retune import AutotuneSettings
from ship_base.units import DEG, wrap_to_pi


#: Overshoot read as none when judging a course change [rad]: paper 1's ``Mp <= 0`` (eq. 7) at a hundredth of a degree,
#: a tenth of a gyro display's resolution. Gains tuned on an identified model sit on the tuner's overshoot boundary
#: (1e-6 deg, :data:`ship_autopilot.tuning.OVERSHOOT_ZERO`), so on the ship itself they pass it by some 1e-4 deg.
OVERSHOOT_RESOLUTION = 0.01 * DEG


def constraints_met(vessel, metrics, change: float) -> dict:
    """Paper 1's constraints (eqs. 7-9) on one course change's metrics: ``{name: met}``.

    ``overshoot``: at most :data:`OVERSHOOT_RESOLUTION`; ``rise`` and ``settling``: within the
    limits of :func:`ship_autopilot.tuning.time_limits` (100 s and 240 s up to 30 deg).
    """
    from ship_autopilot.objective import time_limits

    rise, settle = time_limits(vessel, np.array([change]))
    return {"overshoot": bool(metrics.overshoot <= OVERSHOOT_RESOLUTION), "rise": bool(metrics.rise_time <= rise[0]),
            "settling": bool(metrics.settling_time <= settle[0])}


# ---- a ROS-free sea trial: the autopilot's core with its autotune, the plant's vessel in a loop ------------------

@dataclass(frozen=True)
class Trial:
    """A sailed trial: the record at the control period, the autotune's outcome, and the course change after it.

    Attributes
    ----------
    t, heading, yaw_rate, rudder, order : ndarray
        Sim time [s], heading [rad] (unwrapped), yaw rate [rad/s], rudder angle and order [rad].
    result : AutotuneResult or None
        None: no autotune was sailed.
    t_change : float
        Sim time of the course change [s].
    change : StepMetrics
        Paper 1's metrics of the change (:func:`ship_autopilot.metrics.step_metrics`) over ``window``.
    gains : PDGains
        The gains that steered the change.
    """

    t: np.ndarray
    heading: np.ndarray
    yaw_rate: np.ndarray
    rudder: np.ndarray
    order: np.ndarray
    result: Optional[AutotuneResult]
    t_change: float
    change: object
    gains: PDGains


def sea_trial(vessel, gains: PDGains, settings: Optional[AutotuneSettings] = None, change: float = 30.0 * DEG, window: float = 400.0,
              steady: float = 0.05 * DEG, t_max: float = 20000.0) -> Trial:
    """Sail ``vessel`` (an :class:`ship_sim.ore_carrier.OreCarrier`) with the autopilot's core from rest on course 0.

    With ``settings`` an autotune is ordered at t = 0; once it has ended and the heading error is
    within ``steady`` [rad] (and the yaw rate within ``steady`` per 100 s), the course ``change``
    [rad] is ordered and sailed for ``window`` [s] (the tuner's step-response length). Without, the
    change is ordered at t = 0: the shipped gains' response from rest, as the tuner measures it.
    The worker runs inside the state that ends the zigzag, so the trial is deterministic.
    """
    from ship_autopilot.core import AutopilotCore
    from ship_autopilot.metrics import step_metrics
    from ship_base.units import NS

    dt = vessel.sample_period
    i_yaw, i_steer = vessel.joint_names.index("yaw"), vessel.joint_names.index(vessel.steering_joint)
    core = AutopilotCore(gains, vessel.steering_limit, sample_period=dt)
    core.set_course(0.0, 0)
    if settings is not None:
        core.autotune = Autotune(vessel.params, settings, dt)
    x = vessel.initial_state(0.0)
    n = int(round(t_max / dt))
    rows = np.empty((n + 1, 5))
    t_change, k_end = (0.0, int(round(window / dt))) if settings is None else (math.nan, n)
    for k in range(n + 1):
        t = k * dt
        position, velocity = vessel.joint_state(t, x)
        heading, rate, rudder = float(position[i_yaw]), float(velocity[i_yaw]), float(position[i_steer])
        if k == 0 and settings is None:
            core.set_course(change % (2 * math.pi), 0)
        if k == 1 and settings is not None:  # once engaged: the first state gave the core its heading
            reason = core.start_autotune()
            if reason:
                raise ValueError(f"autotune refused: {reason}")
        reply = core.state(k * int(round(dt * NS)), heading, rate, rudder=rudder)
        rows[k] = (t, heading, rate, rudder, reply.command)
        if (math.isnan(t_change) and k > 1 and not core.autotune.active and abs(wrap_to_pi(heading)) <= steady and abs(rate) <= steady / 100.0):
            t_change, k_end = t + dt, min(n, k + 1 + int(round(window / dt)))
            core.set_course(change % (2 * math.pi), int(round(t_change * NS)))
        if k >= k_end:
            break
        x = vessel.step(t, x, (reply.command,))
    if math.isnan(t_change):
        raise RuntimeError(f"the trial did not reach its course change in {t_max:g} s")
    t, psi, r, delta, order = rows[: k + 1].T
    psi = np.unwrap(psi)
    metrics = step_metrics(t, psi, r, delta, 0.0, change, t_change, vessel.time_scale, vessel.energy_loss)
    result = core.autotune.result if core.autotune is not None else None
    return Trial(t, psi, r, delta, order, result, t_change, metrics, core.gains)
