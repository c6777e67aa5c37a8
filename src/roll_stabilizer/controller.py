"""The roll stabilizer as a steppable controller: state feedback plus the weight filters' dynamics.

An FW-LQR gain (eq. 43) feeds back the augmented state ``X = [x x1 x2]``: the plant state x and
the states of the weight filters W1 (driven by ``y = C x``) and W2 (driven by u). On the ship
the filter states do not exist, so the controller runs them itself::

    xi = [x1 x2],   xi' = A_xi xi + B_xi_x x + B_xi_u u,   u = sat(-K_x x - K_xi xi)

A plain LQR is the same object with no filter states. :func:`step` is pure: the caller holds
the controller state and passes it back.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from roll_stabilizer.fwlqr import AugmentedPlant
from roll_stabilizer.lqr import LqrResult
from roll_stabilizer.statespace import INPUT_ORDER, Actuator


@dataclass(frozen=True)
class FwLqrController:
    """A continuous-time controller with internal (weight-filter) states and saturated outputs.

    Attributes
    ----------
    K_x : ndarray, shape (2, 8)
        Gain on the plant state ``[v p r phi psi alpha delta' delta]``, rows for
        ``u = [alpha_c, delta_c]``; the row of an unselected actuator is zero.
    K_xi : ndarray, shape (2, k)
        Gain on the controller's filter states.
    A_xi : ndarray, shape (k, k)
    B_xi_x : ndarray, shape (k, 8)
        Filter input from the plant state (``B1 C`` of eq. 39, zero rows for W2).
    B_xi_u : ndarray, shape (k, 2)
        Filter input from the applied command (``B2`` of eq. 39).
    limits : ndarray, shape (2,)
        Command saturation [rad] (paper: fin 20 deg, pod 5 deg).
    sample_period : float
        Period [s] for which the exact (zero-order-hold) discretisation is precomputed; other
        ``dt`` values are discretised on the fly.
    """

    K_x: np.ndarray
    K_xi: np.ndarray
    A_xi: np.ndarray
    B_xi_x: np.ndarray
    B_xi_u: np.ndarray
    limits: np.ndarray
    sample_period: float
    _phi: np.ndarray = field(init=False, repr=False, compare=False)
    _gamma: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.sample_period > 0.0:
            raise ValueError(f"controller sample_period must be positive, found {self.sample_period!r}")
        phi, gamma = self._discretise(self.sample_period)
        object.__setattr__(self, "_phi", phi)
        object.__setattr__(self, "_gamma", gamma)

    @property
    def n_states(self) -> int:
        """Number of internal filter states."""
        return self.A_xi.shape[0]

    def initial_state(self) -> np.ndarray:
        """Filter states at rest (zeros)."""
        return np.zeros(self.n_states)

    def _discretise(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact ZOH discretisation of ``xi' = A xi + [B_x B_u] [x; u]`` over ``dt``."""
        k = self.n_states
        inputs = np.hstack([self.B_xi_x, self.B_xi_u])
        if k == 0:
            return np.zeros((0, 0)), np.zeros((0, inputs.shape[1]))
        M = np.zeros((k + inputs.shape[1], k + inputs.shape[1]))
        M[:k, :k] = self.A_xi
        M[:k, k:] = inputs
        E = scipy.linalg.expm(M * dt)
        return E[:k, :k], E[:k, k:]

    def command(self, state: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Saturated command ``u = sat(-K_x x - K_xi xi)`` [rad] for plant state ``x``, shape (..., 2)."""
        u = -(np.asarray(x, dtype=float) @ self.K_x.T) - np.asarray(state, dtype=float) @ self.K_xi.T
        return np.clip(u, -self.limits, self.limits)


def step(controller: FwLqrController, state: np.ndarray, x: np.ndarray, dt: float, active: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """One control period: the command for now and the filter state one period later.

    The command uses the filter state at the start of the period (no algebraic loop); the filters
    then advance exactly over ``dt`` with x and the applied (saturated) u held. Before switch-on
    (``active=False``) the command is zero but the filters keep running, so switching on causes
    no filter transient.

    Parameters
    ----------
    controller : FwLqrController
    state : ndarray, shape (k,)
        Filter state xi.
    x : ndarray, shape (8,)
        Plant state ``[v p r phi psi alpha delta' delta]`` (SI). Pass psi as the heading error
        relative to the setpoint when an autopilot owns the course.
    dt : float
        Period [s].
    active : bool
        Whether the stabilizer is switched on.

    Returns
    -------
    (u, next_state)
        ``u = [alpha_c, delta_c]`` [rad] and xi after ``dt``.
    """
    x = np.asarray(x, dtype=float)
    state = np.asarray(state, dtype=float)
    u = controller.command(state, x) if active else np.zeros(controller.K_x.shape[0])
    if controller.n_states == 0:
        return u, state
    if dt == controller.sample_period:
        phi, gamma = controller._phi, controller._gamma
    else:
        phi, gamma = controller._discretise(dt)
    return u, phi @ state + gamma @ np.concatenate([x, u])


def controller_from_gain(
    result: LqrResult, aug: AugmentedPlant | None, actuators: tuple[Actuator, ...], limits: np.ndarray, sample_period: float
) -> FwLqrController:
    """Wrap a gain on the selected actuators into a controller on the full ``u = [alpha_c, delta_c]``.

    Parameters
    ----------
    result : LqrResult
        Gain of shape (len(actuators), n) (LQR) or (len(actuators), n + k) (FW-LQR).
    aug : AugmentedPlant or None
        The augmented plant of an FW-LQR design, None for a plain LQR.
    actuators : tuple of Actuator
        Which columns of u the gain rows drive.
    limits : ndarray, shape (2,)
        Saturations [rad] for ``[alpha_c, delta_c]``.
    sample_period : float
        Control period [s].
    """
    m_full = len(INPUT_ORDER)
    rows = [a.column for a in actuators]
    n = result.K.shape[1] if aug is None else aug.n_plant
    k = 0 if aug is None else aug.n_w1 + aug.n_w2
    K_x = np.zeros((m_full, n))
    K_xi = np.zeros((m_full, k))
    K_x[rows] = result.K[:, :n]
    K_xi[rows] = result.K[:, n:]
    A_xi = np.zeros((k, k))
    B_xi_x = np.zeros((k, n))
    B_xi_u = np.zeros((k, m_full))
    if aug is not None:
        A_xi = aug.A[n:, n:]
        B_xi_x = aug.A[n:, :n]  # = [B1 C; 0]
        B_xi_u[:, rows] = aug.B[n:]  # = [0; B2]
    return FwLqrController(
        K_x=K_x, K_xi=K_xi, A_xi=A_xi, B_xi_x=B_xi_x, B_xi_u=B_xi_u, limits=np.asarray(limits, dtype=float), sample_period=float(sample_period)
    )
