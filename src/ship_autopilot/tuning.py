"""Tuning the PD autopilot of paper 1 by the RCGA: chromosome codings, the search's variants, :func:`tune`.

The objective it minimises, ``F = J + sum_j w_j g_j^2`` (eq. 8) on a population of gains, is
:mod:`ship_autopilot.objective`'s (:class:`~ship_autopilot.objective.TuningProblem`,
:func:`~ship_autopilot.objective.evaluate`).

How the RCGA searches (:data:`VARIANTS`, run by :func:`tune`):

- ``paper``: the chromosome is ``(kp, kd)`` in the paper's box 0..20000 and the fitness is eq. 6
  (:data:`CODINGS` ``"gains"``);
- ``improved`` (default of ``scripts/tune_autopilot.py``): the same RCGA operators and settings on
  the chromosome ``(log10(1 + kd), log10(T_d))``, ``T_d = kd / kp`` the derivative time [s]
  (:data:`CODINGS` ``"log_kd_td"``), with rank fitness on the same F
  (:func:`ship_autopilot.rcga.rank_fitness`). On the ore carrier the feasible set of the 30 deg
  problem is a wedge along ``T_d`` = 40..47 s whose tip, the optimum, lies at kd ~ 430 (kp ~ 9),
  0.05 % into the paper's box: uniform in (kp, kd), the initial population almost never samples it
  and the axis-wise crossover (blend kp, swap kd) throws children off the wedge. In
  ``(log kd, log T_d)`` the wedge is axis-aligned and its tip is mid-box. See
  ``docs/autopilot_tuning.md`` for the benchmark.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ship_autopilot import rcga
from ship_autopilot.objective import Evaluation, TuningProblem, evaluate

#: search range of paper 1, sec. 4.2, for both gains (our units: kp rad/rad, kd s)
BOUNDS = (np.array([0.0, 0.0]), np.array([20000.0, 20000.0]))


@dataclass(frozen=True)
class GeneCoding:
    """How a chromosome (a row of the RCGA population) maps to the gains.

    Attributes
    ----------
    lower, upper : ndarray, shape (2,)
        Gene bounds of the box the RCGA searches.
    decode : callable
        ``decode(pop) -> (kp, kd)`` for ``pop`` of shape ``(N, 2)``; [rad/rad], [s]; always inside
        the paper's box :data:`BOUNDS`.
    encode : callable
        ``encode(kp, kd) -> pop``, the inverse of ``decode`` where it exists.
    """

    lower: np.ndarray
    upper: np.ndarray
    decode: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    encode: Callable[[np.ndarray, np.ndarray], np.ndarray]


_GAIN_MAX = float(BOUNDS[1][0])
#: smallest derivative time T_d = kd / kp of the log coding [s]: with T_d >= 1 s, kp <= kd <= 20000
#: stays inside the paper's box (the steering gear alone has T_E = 2.5 s and the hull T1 ~ 300 s,
#: so T_d < 1 s is no useful design)
_TD_MIN = 1.0


def _decode_gains(pop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pop = np.atleast_2d(pop)
    return pop[:, 0], pop[:, 1]


def _encode_gains(kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    return np.column_stack([np.atleast_1d(kp), np.atleast_1d(kd)]).astype(float)


def _decode_log_kd_td(pop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pop = np.atleast_2d(pop)
    kd = np.clip(np.power(10.0, pop[:, 0]) - 1.0, 0.0, _GAIN_MAX)  # clip: rounding of 10**log10(20001)
    kp = np.minimum(kd / np.power(10.0, pop[:, 1]), _GAIN_MAX)
    return kp, kd


def _encode_log_kd_td(kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    kp, kd = np.atleast_1d(np.asarray(kp, dtype=float)), np.atleast_1d(np.asarray(kd, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        td = kd / kp
    tol = 1e-9  # rounding of the decode at the box corners
    bad = ~((kp > 0.0) & (td >= _TD_MIN * (1 - tol)) & (td <= _GAIN_MAX * (1 + tol)) & (kd <= _GAIN_MAX * (1 + tol)))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"gains outside the log coding: kp={kp[i]!r}, kd={kd[i]!r} s; expected kp > 0, kd <= {_GAIN_MAX:g} s and "
            f"{_TD_MIN:g} s <= kd/kp <= {_GAIN_MAX:g} s"
        )
    return np.column_stack([np.log10(1.0 + kd), np.log10(np.clip(td, _TD_MIN, _GAIN_MAX))])


#: chromosome codings (key of :attr:`TunerVariant.coding`)
CODINGS: dict[str, GeneCoding] = {
    # the paper's: genes are the gains, 0 <= kp, kd <= 20000 (sec. 4.2)
    "gains": GeneCoding(BOUNDS[0].copy(), BOUNDS[1].copy(), _decode_gains, _encode_gains),
    # genes log10(1 + kd) in [0, log10(20001)] and log10(T_d), T_d = kd / kp in [1, 20000] s: the
    # decoded gains fill the part kd >= kp of the paper's box, log-uniformly
    "log_kd_td": GeneCoding(
        np.array([0.0, np.log10(_TD_MIN)]), np.array([np.log10(1.0 + _GAIN_MAX), np.log10(_GAIN_MAX)]), _decode_log_kd_td, _encode_log_kd_td
    ),
}


@dataclass(frozen=True)
class TunerVariant:
    """An RCGA set-up: chromosome coding (key of :data:`CODINGS`) and operator settings."""

    coding: str
    config: rcga.RCGAConfig
    summary: str

    def __post_init__(self) -> None:
        if self.coding not in CODINGS:
            raise ValueError(f"unknown coding {self.coding!r}; expected one of: {', '.join(CODINGS)}")


#: the RCGA as published, and the variant used by default (same operators and settings; see module docstring)
VARIANTS: dict[str, TunerVariant] = {
    "paper": TunerVariant("gains", rcga.RCGAConfig(), "paper 1 as published: genes (kp, kd) in 0..20000, eq. 6 fitness"),
    "improved": TunerVariant(
        "log_kd_td", rcga.RCGAConfig(fitness="rank"),
        "paper 1's operators on genes (log10(1+kd), log10(kd/kp)) within 0..20000, rank fitness on the same F",
    ),
}


def make_objective(problem: TuningProblem, coding: str = "gains", compiled: bool = True) -> Callable[[np.ndarray], np.ndarray]:
    """``objective(pop) -> F`` for :func:`ship_autopilot.rcga.minimize`, chromosomes decoded by ``CODINGS[coding]``.

    With the default ``"gains"`` coding ``pop[:, 0] = kp``, ``pop[:, 1] = kd``. ``compiled``: see :func:`evaluate`.
    """
    if coding not in CODINGS:
        raise ValueError(f"unknown coding {coding!r}; expected one of: {', '.join(CODINGS)}")
    decode = CODINGS[coding].decode

    def objective(pop: np.ndarray) -> np.ndarray:
        kp, kd = decode(pop)
        return evaluate(problem, kp, kd, compiled).F

    return objective


@dataclass(frozen=True)
class TuningResult:
    """Outcome of :func:`tune`: the best gains, their objective and metrics, and the RCGA run."""

    kp: float
    kd: float
    F: float
    evaluation: Evaluation
    run: rcga.RCGAResult
    variant: str


def tune(
    problem: TuningProblem,
    rng: np.random.Generator,
    variant: str = "improved",
    population: int = 50,
    generations: int = 100,
    callback: Optional[Callable[[int, float], None]] = None,
    compiled: bool = True,
) -> TuningResult:
    """Tune the PD gains for ``problem`` by the RCGA variant ``VARIANTS[variant]``.

    Parameters
    ----------
    problem : TuningProblem
    rng : numpy.random.Generator
        The only source of randomness.
    variant : str
        Key of :data:`VARIANTS` (``"paper"`` or ``"improved"``).
    population, generations : int
        Replace the variant's settings (the paper: 50; generations not stated, 100 here).
    callback : callable, optional
        ``callback(generation, best_F)``, see :func:`ship_autopilot.rcga.minimize`.
    compiled : bool
        Evaluate through the compiled loop (default) or the numpy reference (:func:`evaluate`):
        the same F, bit for bit, so the same run.
    """
    if variant not in VARIANTS:
        raise ValueError(f"unknown RCGA variant {variant!r}; expected one of: {', '.join(VARIANTS)}")
    v = VARIANTS[variant]
    coding = CODINGS[v.coding]
    config = dataclasses.replace(v.config, population=population, generations=generations)
    run = rcga.minimize(make_objective(problem, v.coding, compiled), coding.lower, coding.upper, rng, config, callback)
    kp, kd = coding.decode(run.x[None, :])
    ev = evaluate(problem, kp, kd, compiled)
    return TuningResult(kp=float(kp[0]), kd=float(kd[0]), F=float(run.F), evaluation=ev, run=run, variant=variant)


__all__ = ["BOUNDS", "CODINGS", "VARIANTS", "GeneCoding", "TunerVariant", "TuningResult", "make_objective", "tune"]
