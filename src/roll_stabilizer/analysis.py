"""Frequency-domain view of the stabilized ship: closed-loop RAO, expected roll RMS, closed-loop poles.

A 400 s run with the controller on at 200 s (the paper's protocol) estimates a roll RMS from about
nine roll periods of our 21.5 s resonance; the estimate swings by +-10-15 points with the random
phases of the sea. The linear closed loop gives the *expected* value, free of that noise and of the
switch-on transient: for a stationary sea with spectrum S(w),

    sigma_phi^2 = integral |H_phi(w)|^2 S(w) dw

with H_phi the roll response per metre of wave amplitude of the ship with its controller. The ship
side is :func:`ship_sim.cruise.model.impedance` (frequency-dependent A(w), B(w) at the encounter
frequency, as :func:`ship_sim.cruise.model.rao`); the controller is the run-time
:class:`~roll_stabilizer.controller.FwLqrController` with its weight filters, the fin a first-order
lag (eq. 10) and the pod a second-order servo (eq. 16), all linear and continuous: **saturation is
not modelled** (the time domain falls below these values when fins or pods hit their limits), nor
the 0.1 s sampling of the controller (under 1 deg of phase at the roll resonance).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from roll_stabilizer.controller import FwLqrController
from roll_stabilizer.statespace import ALPHA, DELTA, DELTA_RATE, P, PHI, PSI, R, V


def controller_response(controller: FwLqrController, omega: np.ndarray) -> np.ndarray:
    """Gain ``K(jw)`` with ``u = -K(jw) x`` of the controller with its filter states eliminated.

    From ``xi = (jw - A_xi)^-1 (B_xi_x x + B_xi_u u)`` and ``u = -K_x x - K_xi xi`` (eq. 43):
    ``K = (I + K_xi Phi B_xi_u)^-1 (K_x + K_xi Phi B_xi_x)``, ``Phi = (jw I - A_xi)^-1``.

    Parameters
    ----------
    controller : FwLqrController
    omega : ndarray, shape (n,)
        Frequencies [rad/s].

    Returns
    -------
    ndarray, shape (n, 2, 8), complex
    """
    omega = np.asarray(omega, dtype=float)
    k = controller.n_states
    K_x = np.broadcast_to(controller.K_x.astype(complex), omega.shape + controller.K_x.shape)
    if k == 0:
        return np.array(K_x)
    s = 1j * omega[:, None, None]
    phi = np.linalg.inv(s * np.eye(k) - controller.A_xi)
    lhs = np.eye(controller.K_x.shape[0]) + controller.K_xi @ phi @ controller.B_xi_u
    return np.linalg.solve(lhs, K_x + controller.K_xi @ phi @ controller.B_xi_x)


def closed_loop_rao(model, controller: Optional[FwLqrController], omega: np.ndarray, direction: float) -> np.ndarray:
    """Response (y, phi, psi) per metre of wave amplitude with the stabilizer in the loop [m/m, rad/m].

    Solves, at each wave frequency w (encounter frequency w_e on the radiation side), for the
    displacements eta = (y, phi, psi) and the fin and pod angles

    ``Z(w_e) eta - F_a alpha - F_d delta = X(w)``, ``alpha = G_fin u_1``, ``delta = G_pod u_2``,
    ``u = -K(jw_e) x(eta, alpha, delta)``

    with ``x = [v p r phi psi alpha delta' delta]``, ``v = jw_e y`` etc., ``F_a, F_d`` the fin and pod
    force derivatives of the linear model (eqs. 5-16 at zero deflection).

    Parameters
    ----------
    model : ship_sim.cruise.model.CruiseShipModel
    controller : FwLqrController or None
        None gives the open-loop :func:`ship_sim.cruise.model.rao`.
    omega : ndarray, shape (n,)
        Wave frequencies [rad/s], inside the hydrodynamic database.
    direction : float
        Wave propagation direction relative to the bow, clockwise [rad] (pi/2: beam seas from port).

    Returns
    -------
    ndarray, shape (n, 3), complex
    """
    from ship_sim.cruise.model import impedance, rao
    from ship_sim.cruise.waves import encounter_frequency

    omega = np.asarray(omega, dtype=float)
    if controller is None:
        return rao(model, omega, direction)
    we = np.abs(encounter_frequency(omega, model.speed, direction))
    n = omega.shape[0]
    excitation = model.db.excitation(omega, direction)
    matrix = np.zeros((n, 5, 5), dtype=complex)  # unknowns z = [y, phi, psi, alpha, delta]
    matrix[:, :3, :3] = impedance(model, we)
    rhs = np.zeros((n, 5), dtype=complex)
    rhs[:, :3] = excitation
    s = 1j * we
    # x = T z for x = [v p r phi psi alpha delta' delta]
    T = np.zeros((n, 8, 5), dtype=complex)
    T[:, V, 0], T[:, P, 1], T[:, R, 2] = s, s, s
    T[:, PHI, 1] = T[:, PSI, 2] = T[:, ALPHA, 3] = T[:, DELTA, 4] = 1.0
    T[:, DELTA_RATE, 4] = s
    fp, pp = model.params.fins, model.params.pods
    g_fin = 1.0 / (1.0 + fp.time_constant * s)
    g_pod = pp.natural_frequency**2 / (s**2 + 2.0 * pp.damping_ratio * pp.natural_frequency * s + pp.natural_frequency**2)
    loop = controller_response(controller, we) @ T  # u = -loop z, shape (n, 2, 5)
    matrix[:, :3, 3] = -model.fin_gain
    matrix[:, :3, 4] = -model.pod_gain
    matrix[:, 3] = g_fin[:, None] * loop[:, 0]
    matrix[:, 4] = g_pod[:, None] * loop[:, 1]
    matrix[:, 3, 3] += 1.0
    matrix[:, 4, 4] += 1.0
    return np.linalg.solve(matrix, rhs[..., None])[:, :3, 0]


def spectral_rms(response: np.ndarray, spectrum: np.ndarray, omega: np.ndarray) -> float:
    """RMS of a linear response to a stationary sea, ``sqrt(integral |H|^2 S dw)`` (trapezoidal rule).

    Parameters
    ----------
    response : ndarray, shape (n,)
        Complex response H per metre of wave amplitude at ``omega``.
    spectrum : ndarray, shape (n,)
        Wave spectrum S(w) [m^2 s/rad].
    omega : ndarray, shape (n,)
        Frequencies [rad/s], increasing and covering the spectrum's energy.

    Returns
    -------
    float
        RMS in the unit of H times m (rad for a roll RAO in rad/m).
    """
    return float(np.sqrt(np.trapezoid(np.abs(response) ** 2 * spectrum, omega)))


def closed_loop_matrix(A: np.ndarray, B: np.ndarray, controller: FwLqrController) -> np.ndarray:
    """State matrix of a linear plant ``x' = A x + B u`` (eqs. 17-19) closed by the controller, filters included.

    With ``xi' = A_xi xi + B_xi_x x + B_xi_u u`` and ``u = -K_x x - K_xi xi`` (eq. 43), the state
    ``[x; xi]`` obeys ``[x; xi]' = M [x; xi]`` (plus the disturbance on x).

    Parameters
    ----------
    A : ndarray, shape (8, 8)
    B : ndarray, shape (8, 2)
        Of :func:`ship_sim.cruise.model.linear_model` (columns ``[alpha_c, delta_c]``).
    controller : FwLqrController

    Returns
    -------
    ndarray, shape (8 + k, 8 + k)
        M [1/s].
    """
    n, k = A.shape[0], controller.n_states
    closed = np.zeros((n + k, n + k))
    closed[:n, :n] = A - B @ controller.K_x
    closed[:n, n:] = -B @ controller.K_xi
    closed[n:, :n] = controller.B_xi_x - controller.B_xi_u @ controller.K_x
    closed[n:, n:] = controller.A_xi - controller.B_xi_u @ controller.K_xi
    return closed


def closed_loop_poles(A: np.ndarray, B: np.ndarray, controller: FwLqrController) -> np.ndarray:
    """Eigenvalues of :func:`closed_loop_matrix` [1/s], shape (8 + k,).

    Used to check a gain on a plant other than the one it was designed for (Table 5: a gain
    designed for the catalogue pod on a slower one); the design itself always has Re < 0.
    """
    return np.linalg.eigvals(closed_loop_matrix(A, B, controller))


def steady_turn(A: np.ndarray, rate: float) -> dict[str, float]:
    """Steady turn of the constant-coefficient model (eqs. 17-19) at yaw rate ``rate`` [rad/s], steered by the pods.

    Sets the accelerations ``v' = p' = r' = 0`` with ``p = 0`` and solves the three force balances
    twice: with the fins at zero (unknowns v, phi, delta: the heel the turn causes) and with zero
    heel (unknowns v, alpha, delta: the fin angle that would hold the ship upright).

    Parameters
    ----------
    A : ndarray, shape (8, 8)
        State matrix of :func:`ship_sim.cruise.model.linear_model`. The potential damping b(w) of
        the frozen frequency enters the result: take the database's lowest frequency (a turn is
        slow), where it matches the time-domain plant's steady turn to 1 % (tested).
    rate : float
        Yaw rate [rad/s], + to starboard.

    Returns
    -------
    dict
        ``heel`` [rad] and ``pod`` [rad] with the fins at zero; ``fin_to_hold`` [rad] and
        ``pod_upright`` [rad] with zero heel.
    """
    rhs = -A[0:3, R] * rate
    _, heel, pod = np.linalg.solve(A[0:3][:, [V, PHI, DELTA]], rhs)
    _, fin, pod_upright = np.linalg.solve(A[0:3][:, [V, ALPHA, DELTA]], rhs)
    return {"heel": float(heel), "pod": float(pod), "fin_to_hold": float(fin), "pod_upright": float(pod_upright)}
