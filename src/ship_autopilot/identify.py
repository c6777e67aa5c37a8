"""Nomoto's first-order model identified from a manoeuvre's record (heading, yaw rate, rudder).

The model is ``T r_dot + r = K (delta + delta_0)`` with ``psi_dot = r`` (Nomoto 1957; Fossen 2011,
sec. 7.2): gain ``K`` [1/s], time constant ``T`` [s] and a rudder offset ``delta_0`` [rad], the
rudder angle that holds a straight course (a bias from asymmetry, wind or current). For a ship of
Nomoto's second order, ``K (1 + T3 s) / ((1 + T1 s)(1 + T2 s))``, the first-order fit gives the
same ``K`` and ``T`` close to ``T1 + T2 - T3`` (the equivalent time constant of paper 1's eq. 2).

The fit is a prediction-error (output-error) fit: the yaw rate simulated from the measured rudder,
the rudder held over each sample (exact discretisation), against the measured yaw rate, by
:func:`scipy.optimize.least_squares`; an equation-error least-squares fit starts it. Its quality
is reported (fit percentages, parameter standard errors), and a record that cannot support the
model is refused: too short, saturated or too noisy (:class:`IdentificationRefused`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import cont2discrete, lfilter


class IdentificationRefused(ValueError):
    """The record cannot support the model; ``reason`` is ``too_short``, ``saturated``, ``too_noisy`` or ``unstable``."""

    def __init__(self, reason: str, message: str):
        super().__init__(f"identification refused ({reason}): {message}")
        self.reason = reason


@dataclass(frozen=True)
class ManoeuvreRecord:
    """A manoeuvre's record at a constant sample period.

    Attributes
    ----------
    dt : float
        Sample period [s].
    heading : array
        Heading psi [rad], unwrapped or wrapped (it is unwrapped here).
    yaw_rate : array
        Yaw rate r [rad/s].
    rudder : array
        Rudder angle delta [rad] (the measured angle, not the order).
    """

    dt: float
    heading: np.ndarray
    yaw_rate: np.ndarray
    rudder: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.rudder)
        if not (len(self.heading) == len(self.yaw_rate) == n):
            raise ValueError(f"record: heading, yaw rate and rudder must have one length, found {len(self.heading)}, {len(self.yaw_rate)}, {n}")
        if not self.dt > 0.0:
            raise ValueError(f"record: expected a positive sample period, found {self.dt}")
        for name in ("heading", "yaw_rate", "rudder"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"record: {name} holds a NaN or an infinity")


@dataclass(frozen=True)
class Nomoto:
    """Nomoto's yaw model ``r / (delta + delta_0) = K (1 + T3 s) / ((1 + T1 s)(1 + T2 s))``; first order when ``T2 = T3 = 0``.

    Attributes
    ----------
    K : float
        Rudder gain [1/s].
    T1, T2, T3 : float
        Time constants [s] (paper 1's eq. 2, dimensional).
    offset : float
        Rudder offset delta_0 [rad].
    """

    K: float
    T1: float
    T2: float = 0.0
    T3: float = 0.0
    offset: float = 0.0

    @property
    def order(self) -> int:
        return 1 if self.T2 == 0.0 and self.T3 == 0.0 else 2

    @property
    def T(self) -> float:
        """The equivalent first-order time constant ``T1 + T2 - T3`` [s]."""
        return self.T1 + self.T2 - self.T3

    def transfer(self) -> tuple[list, list]:
        """Numerator and denominator of the rudder-to-yaw-rate transfer function, in powers of ``s``."""
        return [self.K * self.T3, self.K], [self.T1 * self.T2, self.T1 + self.T2, 1.0]


@dataclass(frozen=True)
class NomotoFit:
    """An identified Nomoto model and the fit's quality.

    Attributes
    ----------
    model : Nomoto
    se_K, se_T, se_offset : float
        Standard errors of K [1/s], of the equivalent time constant T [s] and of the offset [rad],
        from the Jacobian with the residuals' correlation counted (an effective number of
        independent samples from their lag-one autocorrelation).
    fit_rate, fit_heading : float
        Normalised fit [%] of the simulated yaw rate and heading to the record,
        ``100 (1 - |y - y_hat| / |y - mean(y)|)``: 100 is perfect, 0 no better than the mean.
    residual_rms : float
        RMS of the yaw-rate residual [rad/s].
    samples : int
    reversals : int
        Rudder reversals in the record.
    """

    model: Nomoto
    se_K: float
    se_T: float
    se_offset: float
    fit_rate: float
    fit_heading: float
    residual_rms: float
    samples: int
    reversals: int

    def summary(self) -> str:
        """One line for a human: the model, its standard errors and the fit."""
        m = self.model
        second = f" (T1 {m.T1:.1f}, T2 {m.T2:.1f}, T3 {m.T3:.1f} s)" if m.order == 2 else ""
        return (f"order {m.order}: K = {m.K:.5f} +- {self.se_K:.5f} 1/s, T = {m.T:.1f} +- {self.se_T:.1f} s{second}, "
                f"offset = {math.degrees(m.offset):+.2f} +- {math.degrees(self.se_offset):.2f} deg; "
                f"fit {self.fit_rate:.1f} % (yaw rate), {self.fit_heading:.1f} % (heading), {self.samples} samples, {self.reversals} reversals")


@dataclass(frozen=True)
class FitLimits:
    """When a record is refused.

    Attributes
    ----------
    min_reversals : int
        Fewer rudder reversals: too short (each half cycle excites the time constant once).
    min_duration_T : float
        A record shorter than this many identified time constants: too short.
    rudder_limit : float, optional
        The rudder's limit [rad]; None: not checked.
    max_saturated : float
        Fraction of samples at the limit beyond which the record is saturated.
    min_fit : float
        Yaw-rate fit [%] below which the record is too noisy.
    max_relative_se : float
        Standard error of K or T, relative, above which the record is too noisy.
    """

    min_reversals: int = 3
    min_duration_T: float = 2.0
    rudder_limit: Optional[float] = None
    max_saturated: float = 0.05
    min_fit: float = 80.0
    max_relative_se: float = 0.15


def poles(model: Nomoto) -> tuple[float, ...]:
    """The model's time constants with a pole [s]: ``(T1,)`` or ``(T1, T2)``."""
    return (model.T1,) if model.order == 1 else (model.T1, model.T2)


def simulate_nomoto(dt: float, rudder: np.ndarray, model: Nomoto, free: tuple = (), psi0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Yaw rate [rad/s] and heading [rad] of ``model`` driven by ``rudder`` [rad], held over each sample.

    The forced response is exact for a rudder constant between samples (zero-order-hold
    discretisation, :func:`scipy.signal.cont2discrete`); ``free`` adds the response to an initial
    state, ``sum(c_i exp(-t / T_i))`` over the poles [rad/s]. The heading integrates the yaw rate
    by the trapezoidal rule from ``psi0``.
    """
    num, den = model.transfer() if model.order == 2 else ([model.K], [model.T1, 1.0])
    numd, dend, _ = cont2discrete((num, den), dt, method="zoh")
    u = np.asarray(rudder, dtype=float) + model.offset
    r = lfilter(np.ravel(numd), dend, u)
    k = np.arange(len(u))
    for c, T in zip(free, poles(model)):
        r = r + c * np.exp(-k * dt / T)
    psi = psi0 + np.concatenate(([0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * dt)))
    return r, psi


def _fit_percent(y: np.ndarray, y_hat: np.ndarray) -> float:
    spread = np.linalg.norm(y - np.mean(y))
    return float(100.0 * (1.0 - np.linalg.norm(y - y_hat) / spread)) if spread > 0.0 else -math.inf


def reversals(rudder: np.ndarray) -> int:
    """Sign changes of the rudder about the middle of its range, beyond half its amplitude: the zigzag's reversals."""
    centred = np.asarray(rudder, dtype=float) - 0.5 * (np.max(rudder) + np.min(rudder))
    band = 0.5 * np.max(np.abs(centred)) if len(centred) else 0.0
    signs = np.sign(centred[np.abs(centred) > band])
    return int(np.count_nonzero(np.diff(signs)))


def _sandwich(jac: np.ndarray, res: np.ndarray, blocks: int = 10) -> np.ndarray:
    """The parameters' covariance for correlated residuals: ``A^-1 B A^-1`` with ``A = J^T J`` and ``B`` by batch means.

    A disturbance such as paper 1's r_d (eq. 3) leaves residuals correlated over tens of seconds,
    and the white-noise formula ``s^2 A^-1`` then understates the spread. The scores ``J_k e_k``
    summed over ``blocks`` contiguous blocks, each far longer than that correlation, give ``B``
    (the batch-means estimate of their long-run covariance).
    """
    scores = jac * res[:, None]
    sums = np.array([chunk.sum(axis=0) for chunk in np.array_split(scores, blocks)])
    a_inv = np.linalg.pinv(jac.T @ jac)
    return a_inv @ (sums.T @ sums) @ a_inv * blocks / (blocks - 1)


def _model(theta: np.ndarray, order: int) -> Nomoto:
    if order == 1:
        return Nomoto(K=theta[0], T1=math.exp(theta[1]), offset=theta[2])
    return Nomoto(K=theta[0], T1=math.exp(theta[1]), T2=math.exp(theta[2]), T3=theta[3], offset=theta[4])


def _start(dt: float, r: np.ndarray, delta: np.ndarray) -> Nomoto:
    """The first-order model of the equation error ``r[k+1] = a r[k] + b delta[k] + c``, by linear least squares."""
    A = np.column_stack((r[:-1], delta[:-1], np.ones(len(r) - 1)))
    (a, b, c), *_ = np.linalg.lstsq(A, r[1:], rcond=None)
    if not (0.0 < a < 1.0 and b != 0.0):
        raise IdentificationRefused("unstable", f"no stable first-order response in the record (a = {a:.4g}, b = {b:.3g})")
    return Nomoto(K=b / (1.0 - a), T1=-dt / math.log(a), offset=c / b)


def identify_nomoto(record: ManoeuvreRecord, order: int = 2, limits: FitLimits = FitLimits()) -> NomotoFit:
    """The Nomoto model of ``record`` (first or second order), or :class:`IdentificationRefused`.

    Parameters
    ----------
    record : ManoeuvreRecord
        A zigzag (or any manoeuvre that reverses the rudder a few times).
    order : {1, 2}
        A first-order fit of a ship whose zigzag period is far above its time constant's corner
        (a large, directionally stable ship) finds ``K / T`` but not ``K`` and ``T`` apart: the
        second order is the default.
    limits : FitLimits

    Returns
    -------
    NomotoFit
    """
    if order not in (1, 2):
        raise ValueError(f"order: expected 1 or 2, found {order!r}")
    dt, r, delta = record.dt, np.asarray(record.yaw_rate, float), np.asarray(record.rudder, float)
    psi = np.unwrap(np.asarray(record.heading, float))
    n_rev = reversals(delta)
    if n_rev < limits.min_reversals:
        raise IdentificationRefused("too_short", f"{n_rev} rudder reversals, at least {limits.min_reversals} needed")
    if limits.rudder_limit is not None:
        at_limit = float(np.mean(np.abs(delta) >= 0.98 * limits.rudder_limit))
        if at_limit > limits.max_saturated:
            raise IdentificationRefused("saturated", f"the rudder is at its limit {100 * at_limit:.0f} % of the record "
                                        f"(at most {100 * limits.max_saturated:.0f} %)")
    m0 = _start(dt, r, delta)
    free0 = [r[0] - m0.K * (delta[0] + m0.offset)] + [0.0] * (order - 1)  # what the steady response leaves at t = 0
    if order == 1:
        start = [m0.K, math.log(m0.T1), m0.offset]
    else:  # the first-order fit spread over a slow pole, a fast one and a zero that nearly cancels it
        start = [m0.K, math.log(m0.T1), math.log(0.05 * m0.T1), 0.1 * m0.T1, m0.offset]
    start = np.array(start + free0)
    p_model = len(start) - order
    scale = np.array([abs(m0.K)] + [1.0] * (order) + ([m0.T1 * 0.1] if order == 2 else []) + [0.01] + [max(np.abs(r).max(), 1e-6)] * order)

    def output_error(theta: np.ndarray) -> np.ndarray:
        return simulate_nomoto(dt, delta, _model(theta, order), tuple(theta[p_model:]))[0] - r

    sol = least_squares(output_error, start, x_scale=scale)
    theta = sol.x
    model = _model(theta, order)
    if model.order == 2 and model.T2 > model.T1:  # the two poles are interchangeable: T1 is the slow one
        model = Nomoto(model.K, model.T2, model.T1, model.T3, model.offset)
    r_hat, psi_hat = simulate_nomoto(dt, delta, model, tuple(theta[p_model:]), psi[0])
    res = r_hat - r
    n, p = len(r), len(theta)
    cov = _sandwich(sol.jac, res)
    grad_T = np.zeros(p)  # T = T1 + T2 - T3 in the fit's parameters (log T1, log T2, T3)
    grad_T[1] = math.exp(sol.x[1])
    if order == 2:
        grad_T[2], grad_T[3] = math.exp(sol.x[2]), -1.0
    fit = NomotoFit(model=model, se_K=float(math.sqrt(max(cov[0, 0], 0.0))), se_T=float(math.sqrt(max(grad_T @ cov @ grad_T, 0.0))),
                    se_offset=float(math.sqrt(max(cov[p_model - 1, p_model - 1], 0.0))), fit_rate=_fit_percent(r, r_hat),
                    fit_heading=_fit_percent(psi, psi_hat), residual_rms=float(np.sqrt(np.mean(res**2))), samples=n, reversals=n_rev)
    if not (model.K > 0.0 and model.T > 0.0):
        raise IdentificationRefused("unstable", f"no stable model with a positive gain: {fit.summary()}")
    if n * dt < limits.min_duration_T * model.T:
        raise IdentificationRefused("too_short", f"{n * dt:.0f} s of record for T = {model.T:.0f} s, at least {limits.min_duration_T:g} T needed")
    worst = max(fit.se_K / model.K, fit.se_T / model.T)
    if fit.fit_rate < limits.min_fit or worst > limits.max_relative_se:
        raise IdentificationRefused("too_noisy", f"yaw-rate fit {fit.fit_rate:.1f} % (at least {limits.min_fit:g} %), relative standard "
                                    f"error {100 * worst:.0f} % (at most {100 * limits.max_relative_se:.0f} %): {fit.summary()}")
    return fit
