"""Closed-loop course-change simulation of the PD autopilot on the ore carrier, vectorised over gains.

The loop is the one the node graph runs in lockstep: at each control period the plant's gyro
heading and rate go to eq. 4, and the command is held over the period. A population of gains
(shape ``(n,)``) simulates in one pass with states of shape ``(n, 5)``.

Three implementations give the same trajectories:

- :func:`simulate_stepwise` calls the plant's own :func:`ship_sim.ore_carrier.step` each period,
  the ground truth of the model.
- :func:`ship_autopilot.fast_loop.run_reference` (``compiled=False``), the numpy reference of the
  fast loop: one matrix product per control period, equal to :func:`simulate_stepwise` to rounding.
- :mod:`ship_autopilot.compiled` (``compiled=True``, the default), the same loop compiled with
  numba, operation for operation: the same bits as the reference, about 25x faster on the tuner's
  50-member populations (:func:`ship_autopilot.fast_loop.run_compiled`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ship_autopilot import compiled as jit
from ship_autopilot.fast_loop import kernel_args, run_compiled, run_reference
from ship_autopilot.metrics import STEADY_STATE_TAIL
from ship_autopilot.pd import pd_rudder_command
from ship_base.units import wrap_to_pi
from ship_sim import ore_carrier as oc

if TYPE_CHECKING:
    from ship_autopilot.reference import TurnRateReference


@dataclass(frozen=True)
class Trajectory:
    """Sampled closed-loop run; arrays are ``(..., n_steps + 1)`` over time.

    Attributes
    ----------
    t : ndarray
        Sample times [s].
    heading, yaw_rate, rudder, rudder_command, setpoint : ndarray
        Gyro heading psi (unwrapped) [rad], gyro rate psi_dot [rad/s], rudder angle [rad],
        command delta* [rad] (the last sample repeats the previous command), setpoint [rad].
    """

    t: np.ndarray
    heading: np.ndarray
    yaw_rate: np.ndarray
    rudder: np.ndarray
    rudder_command: np.ndarray
    setpoint: np.ndarray


def _schedule(setpoints: list[tuple[float, float]], t: np.ndarray, initial_heading: float) -> np.ndarray:
    ref = np.full(t.size, initial_heading)
    for time, course in sorted(setpoints):
        ref[t >= time - 1e-9] = course
    return ref


def _disturbance_samples(vessel: oc.OreCarrier, t: np.ndarray) -> np.ndarray:
    if getattr(vessel, "disturbance", None) is not None:
        return np.asarray(vessel.disturbance(t), dtype=float)  # same values as vessel.r_d, in one call
    if hasattr(vessel, "disturbance"):
        return np.zeros(t.size)  # vessel.r_d is 0.0 without a disturbance
    return np.array([vessel.r_d(tk) for tk in t])


def simulate(
    vessel: oc.OreCarrier,
    kp: np.ndarray | float,
    kd: np.ndarray | float,
    setpoints: list[tuple[float, float]],
    duration: float,
    initial_heading: float = 0.0,
    compiled: bool = True,
) -> Trajectory:
    """Simulate the PD loop for a setpoint schedule (fast path, same results as :func:`simulate_stepwise`).

    Parameters
    ----------
    vessel : OreCarrier
        Plant (with its realised disturbance, if any).
    kp, kd : array_like
        Gains; arrays of shape ``(n,)`` simulate ``n`` loops at once.
    setpoints : list of (time [s], course [rad])
        Piecewise-constant schedule; before the first entry the autopilot holds ``initial_heading``.
    duration : float
        Length of the run [s].
    initial_heading : float
        Heading at t = 0 [rad].
    compiled : bool
        Run the numba kernel (default) or the numpy reference :func:`~ship_autopilot.fast_loop.run_reference` (same bits).
    """
    p = vessel.params
    n = int(round(duration / p.sample_period))
    kp = np.asarray(kp, dtype=float)
    kd = np.asarray(kd, dtype=float)
    batch = np.broadcast_shapes(kp.shape, kd.shape)
    t = np.arange(n + 1) * p.sample_period
    ref = _schedule(setpoints, t, initial_heading)
    r_d = _disturbance_samples(vessel, t)
    m = int(np.prod(batch))
    run = run_compiled if compiled else run_reference
    out = run(p, np.broadcast_to(kp, batch).reshape(m), np.broadcast_to(kd, batch).reshape(m), ref[:, None], np.full(m, initial_heading), r_d)
    return Trajectory(t=t, setpoint=ref, **{k: v.reshape(batch + (n + 1,)) for k, v in out.items()})


@dataclass(frozen=True)
class _CourseChanges:
    """Inputs of the loop for step responses from rest on heading 0 (see :func:`simulate_course_changes`).

    ``psi_ref`` and ``rate_ref`` are ``(c, n + 1)``, one row per change; member ``j`` of the flat
    batch (changes first, then gains) follows row ``j // (m // c)``.
    """

    t: np.ndarray
    batch: tuple[int, ...]
    kp: np.ndarray
    kd: np.ndarray
    psi_ref: np.ndarray
    rate_ref: np.ndarray | None
    r_d: np.ndarray

    def per_member(self, a: np.ndarray) -> np.ndarray:
        """``(c, n + 1)`` -> ``(n + 1, m)``, member order of the batch (a broadcast view)."""
        c, n1 = a.shape
        return np.broadcast_to(a[:, None, :], (c, self.kp.size // c, n1)).reshape(self.kp.size, n1).T


def _course_changes(
    vessel: oc.OreCarrier,
    kp: np.ndarray | float,
    kd: np.ndarray | float,
    changes: np.ndarray,
    duration: float,
    reference: "TurnRateReference | None",
) -> _CourseChanges:
    p = vessel.params
    n = int(round(duration / p.sample_period))
    changes = np.atleast_1d(np.asarray(changes, dtype=float))
    kp = np.asarray(kp, dtype=float)
    kd = np.asarray(kd, dtype=float)
    batch = changes.shape + np.broadcast_shapes(kp.shape, kd.shape)
    m = int(np.prod(batch))
    t = np.arange(n + 1) * p.sample_period
    if reference is None:
        psi_ref = np.broadcast_to(changes[:, None], (changes.size, n + 1))
        rate_ref = None  # the reference loop's r - 0 is r: no feed-forward term at all
    else:
        from ship_autopilot.reference import reference_trajectory

        psi_ref, rate_ref = reference_trajectory(reference, 0.0, changes, t)
    return _CourseChanges(t, batch, np.broadcast_to(kp, batch).reshape(m), np.broadcast_to(kd, batch).reshape(m), psi_ref, rate_ref,
                          _disturbance_samples(vessel, t))


def simulate_course_changes(
    vessel: oc.OreCarrier,
    kp: np.ndarray | float,
    kd: np.ndarray | float,
    changes: np.ndarray,
    duration: float,
    reference: "TurnRateReference | None" = None,
    compiled: bool = True,
) -> Trajectory:
    """Step responses from rest on heading 0 to each course in ``changes``, for every gain pair, in one pass.

    With ``reference`` the PD tracks the rate-limited course reference of
    :mod:`ship_autopilot.reference` with rate feed-forward,
    ``delta* = -Kp (psi - psi_d) - Kd (psi_dot - psi_d')``; ``setpoint`` then holds psi_d.

    Parameters
    ----------
    vessel : OreCarrier
    kp, kd : array_like
        Gains, broadcast to a common shape ``S``.
    changes : array_like, shape (c,)
        New courses [rad] commanded at t = 0 (the course change, since the start is 0).
    duration : float
        Length of each run [s].
    reference : TurnRateReference, optional
        Course-change reference model (default: the setpoint steps, as in paper 1).
    compiled : bool
        Run the numba kernel (default) or the numpy reference :func:`~ship_autopilot.fast_loop.run_reference` (same bits).

    Returns
    -------
    Trajectory
        Arrays of shape ``(c,) + S + (n_steps + 1,)``; ``setpoint`` is ``(c, n_steps + 1)``.
    """
    cc = _course_changes(vessel, kp, kd, changes, duration, reference)
    if compiled:
        out = run_compiled(vessel.params, cc.kp, cc.kd, cc.psi_ref.T, np.zeros(cc.kp.size), cc.r_d,
                            None if cc.rate_ref is None else cc.rate_ref.T)
    else:
        out = run_reference(vessel.params, cc.kp, cc.kd, cc.per_member(cc.psi_ref), np.zeros(cc.kp.size), cc.r_d,
                   None if cc.rate_ref is None else cc.per_member(cc.rate_ref))
    n1 = cc.t.size
    return Trajectory(t=cc.t, setpoint=np.array(cc.psi_ref), **{k: v.reshape(cc.batch + (n1,)) for k, v in out.items()})


def course_change_metrics(
    vessel: oc.OreCarrier,
    kp: np.ndarray | float,
    kd: np.ndarray | float,
    changes: np.ndarray,
    duration: float,
    reference: "TurnRateReference | None" = None,
    *,
    rise_low: float = 0.1,
    rise_high: float = 0.9,
    settling_band: float = 0.02,
    tail: float = STEADY_STATE_TAIL,
) -> dict[str, np.ndarray]:
    """Step-response metrics of :func:`simulate_course_changes` without the trajectories (compiled).

    What :func:`ship_autopilot.metrics.step_metrics` gives on each change's trajectories, computed
    inside the compiled loop (:func:`ship_autopilot.compiled.course_change_metrics`), same bits
    for two or more gain pairs (a single pair: J and ``heading_cost`` to 1e-15 relative, the
    steady-state error to 1e-15 rad, see :mod:`ship_autopilot.compiled`). Parameters as
    :func:`simulate_course_changes` and :func:`~ship_autopilot.metrics.step_metrics`.

    Returns
    -------
    dict of ndarray, shape ``(c,) + S``
        ``overshoot`` [rad], ``rise_time``, ``settling_time`` [s] (inf where never),
        ``steady_state_error`` [rad], ``energy_loss`` (J, eq. 5), ``heading_cost``
        (``1/2 mean((psi - change)^2)``) and ``bad`` (True where the heading left the finite
        numbers; that member's other values are meaningless).
    """
    p = vessel.params
    cc = _course_changes(vessel, kp, kd, changes, duration, reference)
    changes = np.atleast_1d(np.asarray(changes, dtype=float))
    wrapped = np.array([float(wrap_to_pi(c - 0.0)) for c in changes])  # as step_metrics takes the change
    if np.any(np.abs(wrapped) < 1e-9):
        raise ValueError("a course change of zero has no step response; expected nonzero changes")
    if not (0.0 <= rise_low < rise_high <= 1.0):
        raise ValueError(f"expected 0 <= rise_low < rise_high <= 1, found {rise_low!r}, {rise_high!r}")
    per_change = cc.kp.size // changes.size

    def member(a: np.ndarray) -> np.ndarray:
        return np.repeat(a, per_change)

    coeffs = p.energy_loss
    c_rr, c_dd = (np.nan, np.nan) if coeffs is None else (coeffs.a_rr / coeffs.a_vv, coeffs.a_dd / coeffs.a_vv)
    args = kernel_args(p, cc.kp, cc.kd, cc.psi_ref.T, np.zeros(cc.kp.size), cc.r_d, None if cc.rate_ref is None else cc.rate_ref.T)
    raw = jit.course_change_metrics(*args, cc.t, member(changes), member(np.sign(wrapped)), member(np.abs(wrapped)),
                                    float(rise_low), float(rise_high), float(settling_band), float(tail), float(p.time_scale), float(c_rr), float(c_dd))
    out = {k: raw[i].reshape(cc.batch) for i, k in enumerate(jit.METRICS)}
    out["bad"] = out["bad"] != 0.0
    return out


def simulate_stepwise(
    vessel: oc.OreCarrier,
    kp: np.ndarray | float,
    kd: np.ndarray | float,
    setpoints: list[tuple[float, float]],
    duration: float,
    initial_heading: float = 0.0,
) -> Trajectory:
    """Reference implementation of :func:`simulate`: the plant's own ``oc.step`` each period.

    Same parameters and result; about 3x slower. Kept as the ground truth for the fast path.
    """
    p = vessel.params
    dt = p.sample_period
    n = int(round(duration / dt))
    kp = np.asarray(kp, dtype=float)
    kd = np.asarray(kd, dtype=float)
    batch = np.broadcast_shapes(kp.shape, kd.shape)
    x = np.broadcast_to(oc.initial_state(p, initial_heading), batch + (5,)).copy()
    t = np.arange(n + 1) * dt
    ref = _schedule(setpoints, t, initial_heading)
    out = {k: np.empty(batch + (n + 1,)) for k in ("heading", "yaw_rate", "rudder", "rudder_command")}
    r_d = np.array([vessel.r_d(tk) for tk in t])
    for k in range(n + 1):
        rate = oc.yaw_rate(x, p) + r_d[k]
        command = pd_rudder_command(x[..., oc.PSI], ref[k], rate, kp, kd, p.steering.angle_limit)
        out["heading"][..., k] = x[..., oc.PSI]
        out["yaw_rate"][..., k] = rate
        out["rudder"][..., k] = x[..., oc.DELTA]
        out["rudder_command"][..., k] = command
        if k < n:
            x = oc.step(t[k], x, command, r_d[k], p)
    return Trajectory(t=t, setpoint=ref, **out)
