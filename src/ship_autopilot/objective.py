"""The constrained autopilot-tuning objective of paper 1 (eqs. 5, 7-9), evaluated on a whole population.

``F = J + sum_j w_j g_j^2`` (eq. 8) with the penalty only where a constraint is violated (eq. 7):

- ``g1 = -Mp >= 0``: no overshoot (Mp in **degrees**, as the paper's table), ``w1 = 1e50``;
- ``g2 = 100 - t_r >= 0``: rise time within 100 s, ``w2 = 1e30``;
- ``g3 = 240 - t_s >= 0``: settling time within 240 s, ``w3 = 1e30``;

for changes above 30 deg the two time limits grow by the extra angle at the ship's full-rudder
rate of turn (:func:`time_limits`; the paper states them for 30 deg only).

J is the energy-loss index of eq. 5 (:func:`ship_autopilot.metrics.energy_loss_index`: time means
over the run, angles in rad, yaw rate non-dimensional by L/U). Rise time is 10-90 % and settling a
2 % band by default (the choices that reproduce the paper's times best, see
``docs/autopilot_tuning.md``); both are settings of :class:`TuningProblem`.

Objectives (one registry, :data:`OBJECTIVES`):

- ``energy``: eq. 8, J plus penalties (the paper's design);
- ``heading``: the paper's "heading error only" baseline, ``1/2 mean(psi_e^2)`` with no
  constraints (the paper's baseline overshoots 2.03 deg, so it was not constrained).

Several course changes are simulated in the same pass (population x changes). They are combined
by :data:`AGGREGATES`: ``sum`` (default; F summed over the changes, so every violation counts and
J weighs large changes more, as they cost more energy) or ``worst`` (the largest F of any change).

A diverging or never-settling loop gets finite, very large metrics (overshoot 180 deg, times equal
to the run length) and so a finite F: it ranks last without turning the population into NaN.

The search for the gains that minimise it: :mod:`ship_autopilot.tuning`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from ship_autopilot.closed_loop import course_change_metrics, simulate_course_changes
from ship_autopilot.metrics import step_metrics
from ship_autopilot.reference import TurnRateReference
from ship_sim.ore_carrier import OreCarrier

#: penalty weights w1 (overshoot), w2 (rise), w3 (settling) of eq. 9
WEIGHTS = (1e50, 1e30, 1e30)
#: finite stand-in for the overshoot of a run whose heading is NaN/inf [rad]
_DIVERGED_OVERSHOOT = np.pi


def _sum(F: np.ndarray) -> np.ndarray:
    return np.sum(F, axis=0)


def _worst(F: np.ndarray) -> np.ndarray:
    return np.max(F, axis=0)


#: how the per-change objectives (shape (changes, N)) become one F per member
AGGREGATES: dict[str, Callable[[np.ndarray], np.ndarray]] = {"sum": _sum, "worst": _worst}


@dataclass(frozen=True)
class Evaluation:
    """Per-change metrics of a population (arrays of shape ``(changes, N)``) and its objective.

    Angles in rad, times in s. ``F`` has shape ``(N,)``.
    """

    changes: np.ndarray
    overshoot: np.ndarray
    rise_time: np.ndarray
    settling_time: np.ndarray
    steady_state_error: np.ndarray
    energy_loss: np.ndarray
    heading_cost: np.ndarray
    penalty: np.ndarray
    F: np.ndarray

    rise_limit: np.ndarray
    settling_limit: np.ndarray

    def feasible(self, overshoot_tol: float = 0.0) -> np.ndarray:
        """Members meeting every constraint for every change, overshoot up to ``overshoot_tol`` [rad]."""
        ok = (
            (self.overshoot <= max(overshoot_tol, OVERSHOOT_ZERO))
            & (self.rise_time <= self.rise_limit[:, None])
            & (self.settling_time <= self.settling_limit[:, None])
        )
        return np.all(ok, axis=0)


def _heading_objective(ev: dict[str, np.ndarray]) -> np.ndarray:
    return ev["heading_cost"]


def _energy_objective(ev: dict[str, np.ndarray]) -> np.ndarray:
    return ev["energy_loss"] + ev["penalty"]


#: objective name -> per-change F from the evaluated metrics
OBJECTIVES: dict[str, Callable[[dict[str, np.ndarray]], np.ndarray]] = {
    "energy": _energy_objective,
    "heading": _heading_objective,
}


#: overshoot counted as zero in g1 [rad]: 1e-6 deg, far below the gyro's resolution; without it
#: a creeping approach that passes the setpoint by 1e-12 deg (seen on the kd/kp ridge) costs 1e26
OVERSHOOT_ZERO = np.radians(1e-6)


def penalty(
    overshoot: np.ndarray,
    rise_time: np.ndarray,
    settling_time: np.ndarray,
    weights: tuple[float, float, float] = WEIGHTS,
    overshoot_zero: float = OVERSHOOT_ZERO,
    rise_limit: np.ndarray | float = 100.0,
    settling_limit: np.ndarray | float = 240.0,
) -> np.ndarray:
    """Penalty ``P = sum_j w_j g_j^2`` over the violated constraints only (eq. 7).

    Parameters
    ----------
    overshoot : ndarray
        Mp [rad]; the constraint uses degrees, ``g1 = -(Mp - overshoot_zero)`` in deg.
    rise_time, settling_time : ndarray
        t_r, t_s [s], finite.
    overshoot_zero : float
        Overshoot treated as none [rad] (:data:`OVERSHOOT_ZERO`).
    rise_limit, settling_limit : array_like
        The 100 s and 240 s of eq. 9, broadcast against the metrics.
    """
    g1 = -np.degrees(np.maximum(np.asarray(overshoot) - overshoot_zero, 0.0))
    g2 = rise_limit - np.asarray(rise_time)
    g3 = settling_limit - np.asarray(settling_time)
    w1, w2, w3 = weights
    return w1 * np.minimum(g1, 0.0) ** 2 + w2 * np.minimum(g2, 0.0) ** 2 + w3 * np.minimum(g3, 0.0) ** 2


@dataclass(frozen=True)
class TuningProblem:
    """What to tune for: plant, course changes, objective and metric definitions.

    Attributes
    ----------
    vessel : OreCarrier
    course_changes : tuple of float
        Course changes from rest on heading 0 [rad]; nonzero, |change| < pi.
    objective : str
        Key of :data:`OBJECTIVES`.
    aggregate : str
        Key of :data:`AGGREGATES`.
    duration : float
        Length of each step response [s] (J is a time mean over it).
    rise_low, rise_high, settling_band : float
        Metric definitions (see :mod:`ship_autopilot.metrics`).
    reference : TurnRateReference, optional
        Course-change reference model with rate-of-turn limit (beyond the paper); metrics and J
        are still taken against the final course.
    time_margin : float
        Design margin [s] taken off both time limits of :func:`time_limits` (default 0, the
        paper's limits). The optimum sits on the rise-time limit, so gains tuned on a few course
        changes can miss it by milliseconds at changes in between; a margin buys that back.
    """

    vessel: OreCarrier
    course_changes: tuple[float, ...] = (np.radians(30.0),)
    objective: str = "energy"
    aggregate: str = "sum"
    duration: float = 400.0
    rise_low: float = 0.1
    rise_high: float = 0.9
    settling_band: float = 0.02
    reference: Optional[TurnRateReference] = None
    time_margin: float = 0.0
    changes: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        changes = np.atleast_1d(np.asarray(self.course_changes, dtype=float))
        if changes.size == 0:
            raise ValueError("expected at least one course change")
        if not np.all(np.isfinite(changes)):
            raise ValueError(f"course changes must be finite, found {np.degrees(changes).tolist()} deg")
        if np.any(np.abs(changes) < 1e-9):
            raise ValueError("a course change of 0 has no step response; expected nonzero changes")
        if np.any(np.abs(changes) >= np.pi):
            raise ValueError(f"course changes must be smaller than 180 deg, found {np.degrees(changes).tolist()} deg")
        if self.objective not in OBJECTIVES:
            raise ValueError(f"unknown objective {self.objective!r}; expected one of: {', '.join(OBJECTIVES)}")
        if self.aggregate not in AGGREGATES:
            raise ValueError(f"unknown aggregate {self.aggregate!r}; expected one of: {', '.join(AGGREGATES)}")
        if not self.duration > 240.0:
            raise ValueError(f"duration must exceed the 240 s settling limit, found {self.duration!r} s")
        if not (0.0 <= self.time_margin < 50.0):
            raise ValueError(f"time_margin must be in [0, 50) s, found {self.time_margin!r}")
        object.__setattr__(self, "changes", changes)


def time_limits(vessel: OreCarrier, changes: np.ndarray, base_change: float = np.radians(30.0)) -> tuple[np.ndarray, np.ndarray]:
    """Rise and settling limits [s] per course change [rad]: eq. 9's 100 s and 240 s up to 30 deg.

    The paper sets them for a 30 deg change. A larger change cannot be turned faster than the
    ship's steady rate of turn at full rudder, ``r_max = K delta_max`` (2.03 deg/s for the ore
    carrier; with T1 = 294 s even t_r <= 100 s at 90 deg is out of reach), so the limits grow by the
    extra angle at that rate: ``+ (|change| - 30 deg) / r_max``.
    """
    p = vessel.params
    r_max = p.K * p.steering.angle_limit
    extra = np.maximum(np.abs(np.asarray(changes, dtype=float)) - base_change, 0.0) / r_max
    return 100.0 + extra, 240.0 + extra


def _reference_metrics(problem: TuningProblem, kp: np.ndarray, kd: np.ndarray) -> dict[str, np.ndarray]:
    """Per-change metrics of the numpy reference: trajectories of :func:`simulate_course_changes`
    (``compiled=False``) through :func:`ship_autopilot.metrics.step_metrics`; keys as
    :func:`ship_autopilot.closed_loop.course_change_metrics`."""
    p = problem.vessel.params
    tr = simulate_course_changes(problem.vessel, kp, kd, problem.changes, problem.duration, problem.reference, compiled=False)
    keys = ("overshoot", "rise_time", "settling_time", "steady_state_error", "energy_loss", "heading_cost", "bad")
    out = {k: np.empty((problem.changes.size,) + np.broadcast_shapes(kp.shape, kd.shape), dtype=bool if k == "bad" else float) for k in keys}
    for i, change in enumerate(problem.changes):
        heading = tr.heading[i]
        bad = ~np.all(np.isfinite(heading), axis=-1)
        # a diverged run: freeze its (finite) trajectory so metrics stay defined; flagged below
        heading = np.where(bad[..., None], 0.0, heading)
        yaw = np.where(bad[..., None], 0.0, tr.yaw_rate[i])
        rudder = np.where(bad[..., None], 0.0, tr.rudder[i])
        m = step_metrics(
            tr.t, heading, yaw, rudder, 0.0, change, 0.0, p.time_scale, p.energy_loss,
            rise_low=problem.rise_low, rise_high=problem.rise_high, settling_band=problem.settling_band,
        )
        error = heading - change
        out["overshoot"][i], out["rise_time"][i], out["settling_time"][i] = m.overshoot, m.rise_time, m.settling_time
        out["steady_state_error"][i], out["energy_loss"][i] = m.steady_state_error, m.energy_loss
        out["heading_cost"][i] = 0.5 * np.mean(error**2, axis=-1)
        out["bad"][i] = bad
    return out


def evaluate(problem: TuningProblem, kp: np.ndarray, kd: np.ndarray, compiled: bool = True) -> Evaluation:
    """Simulate every gain pair on every course change (one vectorised run) and score them.

    Parameters
    ----------
    problem : TuningProblem
    kp, kd : array_like, shape (N,)
        Gains [rad/rad], [s].
    compiled : bool
        Metrics from the compiled loop (:func:`ship_autopilot.closed_loop.course_change_metrics`,
        default) or from the numpy reference's trajectories (``False``). The two give the same
        bits for ``N >= 2`` (for ``N = 1``, J to 1e-15 relative: :mod:`ship_autopilot.compiled`), so
        the RCGA takes the same path on either.
    """
    kp = np.atleast_1d(np.asarray(kp, dtype=float))
    kd = np.atleast_1d(np.asarray(kd, dtype=float))
    if compiled:
        raw = course_change_metrics(problem.vessel, kp, kd, problem.changes, problem.duration, problem.reference,
                                    rise_low=problem.rise_low, rise_high=problem.rise_high, settling_band=problem.settling_band)
    else:
        raw = _reference_metrics(problem, kp, kd)
    bad, cap = raw["bad"], problem.duration
    huge = 1e6  # J of a diverged run: far above any finite run's (< 10 for |change| < pi)
    out = {
        "overshoot": np.where(bad, _DIVERGED_OVERSHOOT, raw["overshoot"]),
        "rise_time": np.where(bad | ~np.isfinite(raw["rise_time"]), cap, raw["rise_time"]),
        "settling_time": np.where(bad | ~np.isfinite(raw["settling_time"]), cap, raw["settling_time"]),
        "steady_state_error": np.where(bad, np.pi, raw["steady_state_error"]),
        "energy_loss": np.where(bad, huge, raw["energy_loss"]),
        "heading_cost": np.where(bad, huge, raw["heading_cost"]),
    }
    rise_lim, settle_lim = time_limits(problem.vessel, problem.changes)
    rise_lim, settle_lim = rise_lim - problem.time_margin, settle_lim - problem.time_margin
    pen = penalty(out["overshoot"], out["rise_time"], out["settling_time"], rise_limit=rise_lim[:, None], settling_limit=settle_lim[:, None])
    per_change = OBJECTIVES[problem.objective]({**out, "penalty": pen})
    F = AGGREGATES[problem.aggregate](per_change)
    F = np.where(np.isfinite(F), F, 1e300)
    return Evaluation(changes=problem.changes, penalty=pen, F=F, rise_limit=rise_lim, settling_limit=settle_lim, **out)


__all__ = [
    "time_limits", "AGGREGATES", "OBJECTIVES", "OVERSHOOT_ZERO", "WEIGHTS", "Evaluation", "TuningProblem", "evaluate", "penalty",
]
