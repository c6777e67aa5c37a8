"""The ore carrier of paper 1: Nomoto's 2nd-order yaw model with Van Amerongen's steering gear.

Paper 1 is Ahn, Lee, Lee, Choi & So (2009), *PID-type autopilot concerned with propulsive energy*
(``shared/papers/autopilot_pd_rcga_energy_loss.ko.md``).

State vector (SI, NED body axes, heading clockwise from north)::

    x = [xi, xi_dot, psi, delta, delta_ref]

``xi`` is the Nomoto filter state (``r = K (xi + T3 xi_dot)``, see :func:`yaw_rate`), ``psi`` the
gyro heading [rad] (unwrapped), ``delta`` the rudder angle [rad] and ``delta_ref`` the output of the
backlash element, i.e. what the servo follows [rad]. Positive rudder turns the ship to starboard
(``K > 0``), the sign convention of eqs. 2 and 4.

All functions broadcast over leading axes, so ``x`` of shape ``(population, 5)`` simulates a
whole GA population in one call. The yaw-rate disturbance r_d of eq. 3 is a scenario's input, set
in :mod:`ship_sim.yaw_disturbance` and given to :class:`OreCarrier` realised.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Optional

import numpy as np

from ship_base.config import ConfigError, setting

from ship_base.units import DEG
from ship_sim.integrate import rk4_substeps
from ship_sim.signals import HarmonicSum

XI, XI_DOT, PSI, DELTA, DELTA_REF = range(5)
STATE_NAMES = ("xi", "xi_dot", "psi", "delta", "delta_ref")
#: Joints of the ore carrier's ``/ship/state``: gyro heading and rate, rudder angle and rate.
JOINT_NAMES = ("yaw", "rudder")


@dataclass(frozen=True)
class NomotoCoefficients:
    """Non-dimensional Nomoto 2nd-order coefficients (paper 1, Table 2; time unit L/U)."""

    T1: float = setting("T1", lo=0.0, lo_open=True, expect="a positive non-dimensional time constant")
    T2: float = setting("T2", lo=0.0, lo_open=True, expect="a positive non-dimensional time constant")
    T3: float = setting("T3", lo=0.0, expect="a non-negative non-dimensional time constant")
    K: float = setting("K", lo=0.0, lo_open=True, expect="a positive non-dimensional rudder gain")


@dataclass(frozen=True)
class SteeringGear:
    """Electro-hydraulic steering gear after Van Amerongen (1982) / Nomoto, Yoshimura & Kose (1973).

    The command is clipped to ``angle_limit``, passes a backlash of total width ``backlash``
    (``2 delta_b`` in the paper) and drives a first-order servo ``T_E delta_dot = delta_ref - delta``
    whose rate is limited to ``rate_limit``.

    Attributes
    ----------
    time_constant : float
        Servo time constant T_E [s].
    rate_limit : float
        Maximum rudder rate [rad/s].
    backlash : float
        Total backlash width 2*delta_b [rad].
    angle_limit : float
        Rudder angle (and command) limit [rad].
    """

    time_constant: float = setting("time_constant_s", lo=0.0, lo_open=True, expect="a positive time constant in s")
    rate_limit: float = setting("rate_limit_deg_s", scale=DEG, lo=0.0, lo_open=True, expect="a positive rate in deg/s")
    backlash: float = setting("backlash_deg", scale=DEG, lo=0.0, hi=10.0, expect="a backlash width in deg")
    angle_limit: float = setting("angle_limit_deg", scale=DEG, lo=0.0, hi=90.0, lo_open=True, expect="a rudder limit in deg")


@dataclass(frozen=True)
class EnergyLossCoefficients:
    """Non-dimensional resistance coefficients of the energy-loss index J (paper 1, eq. 5, Table 2)."""

    a_vv: float = setting("a_vv", lo=0.0, lo_open=True, expect="a positive coefficient a'_VV")
    a_rr: float = setting("a_rr", lo=0.0, expect="a non-negative coefficient a'_rr")
    a_dd: float = setting("a_dd", lo=0.0, expect="a non-negative coefficient a'_dd")


@dataclass(frozen=True)
class OreCarrierParams:
    """Dimensional parameters of the ore carrier (loaded from ``config/vessels/ore_carrier.yaml``).

    Attributes
    ----------
    length : float
        Length between perpendiculars L [m].
    speed : float
        Service speed U [m/s].
    nomoto : NomotoCoefficients
        Non-dimensional T1', T2', T3', K'.
    steering : SteeringGear
    energy_loss : EnergyLossCoefficients
    sample_period : float
        Control period: the plant publishes its state and takes commands at this period [s].
    substeps : int
        RK4 sub-steps per control period.
    """

    length: float = setting("length_m", lo=1.0, hi=600.0, expect="a ship length in m")
    speed: float = setting("speed_m_s", lo=0.0, hi=30.0, lo_open=True, expect="a positive speed in m/s")
    nomoto: NomotoCoefficients = setting("nomoto")
    steering: SteeringGear = setting("steering_gear")
    energy_loss: EnergyLossCoefficients = setting("energy_loss")
    sample_period: float = setting("sample_period_s", lo=0.001, hi=10.0, expect="a control period in s")
    substeps: int = setting("substeps", lo=1, hi=1000, expect="a number of RK4 sub-steps", default=2)

    def __post_init__(self) -> None:
        if self.nomoto.T2 >= self.nomoto.T1:
            raise ConfigError(f"nomoto: expected T2 < T1 (T1 is the dominant time constant), found T1={self.nomoto.T1}, T2={self.nomoto.T2}")

    @property
    def time_scale(self) -> float:
        """L/U [s], the unit of the non-dimensional times."""
        return self.length / self.speed

    @property
    def T1(self) -> float:
        """Dimensional T1 = T1' L/U [s]."""
        return self.nomoto.T1 * self.time_scale

    @property
    def T2(self) -> float:
        """Dimensional T2 = T2' L/U [s]."""
        return self.nomoto.T2 * self.time_scale

    @property
    def T3(self) -> float:
        """Dimensional T3 = T3' L/U [s]."""
        return self.nomoto.T3 * self.time_scale

    @property
    def K(self) -> float:
        """Dimensional rudder gain K = K' U/L [1/s]."""
        return self.nomoto.K / self.time_scale


def yaw_rate(x: np.ndarray, p: OreCarrierParams) -> np.ndarray:
    """Hull yaw rate r [rad/s] from the Nomoto filter states.

    Eq. 2, ``T1 T2 r'' + (T1 + T2) r' + r = K delta + K T3 delta'``, is realised as
    ``T1 T2 xi'' + (T1 + T2) xi' + xi = delta`` with ``r = K (xi + T3 xi')``: the same transfer
    function ``K (1 + T3 s) / ((1 + T1 s)(1 + T2 s))`` without differentiating the rudder angle.
    """
    return p.K * (x[..., XI] + p.T3 * x[..., XI_DOT])


def derivatives(t: float, x: np.ndarray, u: tuple[np.ndarray, np.ndarray], p: OreCarrierParams) -> np.ndarray:
    """Continuous dynamics ``xdot = f(t, x, u, p)`` (paper 1, eqs. 2 and 3, and the servo).

    Parameters
    ----------
    t : float
        Time [s] (unused: the model is time-invariant).
    x : ndarray, shape (..., 5)
        State, see the module docstring.
    u : tuple of ndarray
        ``(unused, r_d)``: the yaw-rate disturbance r_d [rad/s] of eq. 3. The rudder command acts
        through ``x[DELTA_REF]``, which :func:`step` sets before integrating.
    p : OreCarrierParams

    Returns
    -------
    ndarray, shape (..., 5)
    """
    _, r_d = u
    T1, T2 = p.T1, p.T2
    sg = p.steering
    xdot = np.empty_like(x)
    xdot[..., XI] = x[..., XI_DOT]
    xdot[..., XI_DOT] = (x[..., DELTA] - (T1 + T2) * x[..., XI_DOT] - x[..., XI]) / (T1 * T2)
    xdot[..., PSI] = yaw_rate(x, p) + r_d  # eq. 3: the gyro integrates r + r_d
    xdot[..., DELTA] = np.clip((x[..., DELTA_REF] - x[..., DELTA]) / sg.time_constant, -sg.rate_limit, sg.rate_limit)
    xdot[..., DELTA_REF] = 0.0
    return xdot


def backlash(previous: np.ndarray, command: np.ndarray, width: float) -> np.ndarray:
    """Backlash (play) operator: the output moves only once the input has taken up the play.

    The output stays put while ``|command - previous| <= width / 2`` and otherwise follows the
    command at a distance ``width / 2``.

    Parameters
    ----------
    previous : ndarray
        Output at the previous instant [rad].
    command : ndarray
        Input now [rad].
    width : float
        Total dead band ``2 delta_b`` [rad].
    """
    half = 0.5 * width
    return np.clip(previous, command - half, command + half)


def step_reference(t: float, x: np.ndarray, delta_c: np.ndarray, r_d: np.ndarray, p: OreCarrierParams) -> np.ndarray:
    """Advance one control period with the rudder command held: the reference implementation.

    The command is clipped to the rudder limit, passes the backlash (a memory element, applied
    once per period since the command is constant over it), then :func:`derivatives` is
    integrated with ``p.substeps`` classical RK4 steps (``ship_sim.integrate.rk4_substeps``).
    :func:`step` gives the same result to rounding, about 10x faster.

    Parameters
    ----------
    t : float
        Time at the start of the period [s].
    x : ndarray, shape (..., 5)
    delta_c : ndarray
        Rudder command delta* [rad], broadcastable to ``x[..., 0]``.
    r_d : ndarray
        Yaw-rate disturbance over the period [rad/s].
    p : OreCarrierParams
    """
    sg = p.steering
    x = np.array(x, dtype=float, copy=True)
    command = np.clip(delta_c, -sg.angle_limit, sg.angle_limit)
    x[..., DELTA_REF] = backlash(x[..., DELTA_REF], command, sg.backlash)
    return rk4_substeps(derivatives, t, x, (None, r_d), p, p.sample_period, p.substeps)


@dataclass(frozen=True)
class _PeriodMap:
    """Constants of :func:`step`: the hull's RK4 period map and the servo's constants.

    Attributes
    ----------
    hull : tuple of tuple of float
        Rows (xi, xi_dot, psi) of ``G``: ``z_next = G @ [z (3), delta at the 4 * substeps RK4
        stages, r_d]``, as ``(column, coefficient)`` pairs without the exact zeros.
    h : float
        RK4 sub-step [s].
    substeps : int
    time_constant, rate_limit, half_backlash, angle_limit : float
        Steering gear [s, rad/s, rad, rad].
    K, T3 : float
        Dimensional Nomoto gain [1/s] and time constant [s] (for the yaw rate).
    """

    hull: tuple[tuple[tuple[int, float], ...], ...]
    h: float
    substeps: int
    time_constant: float
    rate_limit: float
    half_backlash: float
    angle_limit: float
    K: float
    T3: float


def hull_period_map(p: OreCarrierParams) -> np.ndarray:
    """Matrix ``G``, shape (3, 3 + 4 * substeps + 1), of ``p.substeps`` RK4 steps of the hull.

    The hull ``z = [xi, xi_dot, psi]`` obeys ``z' = A z + B delta + E r_d`` (eqs. 2-3, the first
    three rows of :func:`derivatives`). Classical RK4 is linear in ``z``, in the rudder angle at
    each of its stages and in ``r_d``, so one control period is exactly
    ``z_next = G @ [z, delta stages (4 per sub-step, in the order k1..k4), r_d]``. G is built by
    pushing basis vectors through the RK4 formula of ``ship_sim.integrate.rk4_step``; the
    autopilot's vectorised closed loop uses the same map.
    """
    T1, T2, T3, K = p.T1, p.T2, p.T3, p.K
    A = np.array([[0.0, 1.0, 0.0], [-1.0 / (T1 * T2), -(T1 + T2) / (T1 * T2), 0.0], [K, K * T3, 0.0]])
    B = np.array([0.0, 1.0 / (T1 * T2), 0.0])
    E = np.array([0.0, 0.0, 1.0])
    h = p.sample_period / p.substeps
    n_in = 3 + 4 * p.substeps + 1
    basis = np.eye(n_in)
    z, stages, r_d = basis[:3], basis[3:-1].reshape(p.substeps, 4, n_in), basis[-1]
    for u in stages:  # z: (3, n_in), one column per input
        k1 = A @ z + np.outer(B, u[0]) + np.outer(E, r_d)
        k2 = A @ (z + 0.5 * h * k1) + np.outer(B, u[1]) + np.outer(E, r_d)
        k3 = A @ (z + 0.5 * h * k2) + np.outer(B, u[2]) + np.outer(E, r_d)
        k4 = A @ (z + h * k3) + np.outer(B, u[3]) + np.outer(E, r_d)
        z = z + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return z


@lru_cache(maxsize=64)
def _period_map(p: OreCarrierParams) -> _PeriodMap:
    G = hull_period_map(p)
    rows = tuple(tuple((j, float(c)) for j, c in enumerate(row) if c != 0.0) for row in G)
    sg = p.steering
    return _PeriodMap(hull=rows, h=p.sample_period / p.substeps, substeps=p.substeps, time_constant=sg.time_constant,
                      rate_limit=sg.rate_limit, half_backlash=0.5 * sg.backlash, angle_limit=sg.angle_limit, K=p.K, T3=p.T3)


def _clip_float(v: float, lo: float, hi: float) -> float:
    return min(max(v, lo), hi)


def _clip_array(v: np.ndarray, lo, hi) -> np.ndarray:
    return np.minimum(np.maximum(v, lo), hi)


def _advance(z: list, delta, delta_ref, command, r_d, m: _PeriodMap, clip) -> list:
    """One period on Python floats or on numpy arrays (the same operations in the same order).

    Backlash and the servo's RK4 stages exactly as :func:`step_reference` computes them (the
    rate limit and the backlash are not linear); the hull through the period map.
    """
    command = clip(command, -m.angle_limit, m.angle_limit)
    delta_ref = clip(delta_ref, command - m.half_backlash, command + m.half_backlash)  # backlash()
    te, rate, h = m.time_constant, m.rate_limit, m.h
    inputs = [z[0], z[1], z[2]]
    for _ in range(m.substeps):  # RK4 of delta' = clip((delta_ref - delta) / T_E, -rate, rate), as rk4_step
        k1 = clip((delta_ref - delta) / te, -rate, rate)
        d2 = delta + 0.5 * h * k1
        k2 = clip((delta_ref - d2) / te, -rate, rate)
        d3 = delta + 0.5 * h * k2
        k3 = clip((delta_ref - d3) / te, -rate, rate)
        d4 = delta + h * k3
        k4 = clip((delta_ref - d4) / te, -rate, rate)
        inputs += [delta, d2, d3, d4]
        delta = delta + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    inputs.append(r_d)
    out = []
    for row in m.hull:
        acc = 0.0
        for j, c in row:
            acc = acc + c * inputs[j]
        out.append(acc)
    return [out[0], out[1], out[2], delta, delta_ref]


def step(t: float, x: np.ndarray, delta_c: np.ndarray, r_d: np.ndarray, p: OreCarrierParams) -> np.ndarray:
    """Advance one control period with the rudder command held (fast; equals :func:`step_reference` to rounding).

    Same model and integrator as :func:`step_reference`: the command is clipped to the rudder
    limit and passes the backlash once per period, then ``p.substeps`` classical RK4 steps of
    :func:`derivatives`. The integration is split exactly: the steering gear (rate limit, not
    linear) runs its own RK4 stages, which only depend on ``delta`` and ``delta_ref``; the hull
    (linear, eqs. 2-3) takes those stage values through the precomputed RK4 period map
    :func:`hull_period_map`. Only the summation order differs from the reference, so the two
    agree to rounding (``tests/test_fast_step.py``: 1e-15 rad per period). A single state (shape
    (5,)) runs on Python floats (numpy's per-call overhead dominates 5 numbers); batches of
    shape (..., 5) run the same operations on arrays, with bit-identical results.

    Parameters
    ----------
    t : float
        Time at the start of the period [s] (unused: the model is time-invariant).
    x : ndarray, shape (..., 5)
    delta_c : ndarray
        Rudder command delta* [rad], broadcastable to ``x[..., 0]``.
    r_d : ndarray
        Yaw-rate disturbance over the period [rad/s].
    p : OreCarrierParams
    """
    return _step(x, delta_c, r_d, _period_map(p))


def _step(x: np.ndarray, delta_c: np.ndarray, r_d: np.ndarray, m: _PeriodMap) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.shape == (5,) and np.ndim(delta_c) == 0 and np.ndim(r_d) == 0:
        xi, xi_dot, psi, delta, delta_ref = x.tolist()
        return np.array(_advance([xi, xi_dot, psi], delta, delta_ref, float(delta_c), float(r_d), m, _clip_float))
    shape = np.broadcast_shapes(x.shape[:-1], np.shape(delta_c), np.shape(r_d))
    cols = [np.broadcast_to(x[..., i], shape) for i in range(5)]
    out = _advance(cols[:3], cols[DELTA], cols[DELTA_REF], np.asarray(delta_c, dtype=float), np.asarray(r_d, dtype=float), m, _clip_array)
    return np.stack(np.broadcast_arrays(*out), axis=-1)


def initial_state(p: OreCarrierParams, heading: float = 0.0, yaw_rate_0: float = 0.0, rudder: float = 0.0) -> np.ndarray:
    """State at rest on ``heading`` [rad], optionally in a steady turn at ``yaw_rate_0`` [rad/s].

    A steady turn needs ``delta = r / K``; ``rudder`` sets the rudder (and servo reference) angle.
    """
    x = np.zeros(5)
    x[XI] = yaw_rate_0 / p.K
    x[PSI] = heading
    x[DELTA] = x[DELTA_REF] = rudder
    return x


@dataclass(frozen=True)
class OreCarrier:
    """The ore carrier as a :class:`ship_sim.vessel.Vessel`: parameters plus a realised disturbance (``YawDisturbance.realise``)."""

    params: OreCarrierParams
    disturbance: Optional[HarmonicSum] = None
    name: str = "ore_carrier"
    joint_names: tuple[str, ...] = JOINT_NAMES
    command_names: tuple[str, ...] = ("rudder",)
    steering_joint: str = "rudder"

    @property
    def sample_period(self) -> float:
        return self.params.sample_period

    @property
    def steering_limit(self) -> float:
        return self.params.steering.angle_limit

    @property
    def time_scale(self) -> float:
        """L/U [s]."""
        return self.params.time_scale

    @property
    def energy_loss(self) -> EnergyLossCoefficients:
        """Coefficients of the energy-loss index J (eq. 5)."""
        return self.params.energy_loss

    def r_d(self, t: float) -> float:
        """Yaw-rate disturbance r_d at ``t`` [rad/s] (zero without a disturbance)."""
        return 0.0 if self.disturbance is None else float(self.disturbance(t))

    def initial_state(self, heading: float = 0.0) -> np.ndarray:
        return initial_state(self.params, heading)

    @cached_property
    def _map(self) -> _PeriodMap:
        return _period_map(self.params)

    def step(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """One control period with ``u = [rudder command]`` [rad] held (:func:`step`)."""
        return _step(x, u[0], self.r_d(t), self._map)

    def joint_state(self, t: float, x: np.ndarray, u: Optional[np.ndarray] = None) -> tuple[np.ndarray, np.ndarray]:
        """``(position, velocity)`` per joint: yaw = gyro heading [rad] and rate [rad/s]; rudder.

        The rates are :func:`derivatives`' ``psi`` and ``delta`` rows, evaluated on floats (the
        servo follows the backlash output ``delta_ref`` held in the state, so ``u`` is not needed).
        """
        m = self._map
        xi, xi_dot, psi, delta, delta_ref = np.asarray(x, dtype=float).tolist()
        yaw_rate_gyro = m.K * (xi + m.T3 * xi_dot) + self.r_d(t)
        rudder_rate = min(max((delta_ref - delta) / m.time_constant, -m.rate_limit), m.rate_limit)
        return np.array([psi, delta]), np.array([yaw_rate_gyro, rudder_rate])
