"""The tuner's fast closed loop of the PD autopilot on the ore carrier: one matrix product per control period.

:func:`run_reference` (numpy, the reference of :mod:`ship_autopilot.compiled` and its test oracle)
performs the RK4 sub-steps of :func:`ship_sim.ore_carrier.step`, but as one matrix product per
control period (:func:`_period_map`): the hull (xi, xi_dot, psi) is linear in the rudder angle,
and the rate-limited servo is linear in its error away from the rate knee, where it falls back to
the servo's own RK4 stages (:func:`_servo_rk4`). It agrees with
:func:`ship_autopilot.closed_loop.simulate_stepwise` to rounding (1e-12 rad typically; the backlash
is discontinuous, so in a chattering high-gain loop, kp ~ 700, rounding can grow to 1e-8 rad). Its
matrix products are ordered sums (:func:`_ordered_product`), not BLAS, so its last bits do not
depend on the BLAS kernel of the machine.

:func:`run_compiled` runs the same loop through the numba kernel
:func:`ship_autopilot.compiled.trajectory`, operation for operation: the same bits, about 25x faster
on the tuner's 50-member populations (numpy's per-call overhead, not arithmetic, is what they cost
the reference); :func:`kernel_args` prepares the compiled kernels' arguments.
``tests/test_compiled_loop.py`` checks that the two agree bit for bit.

Members are flat: ``m`` gain pairs, states of shape ``(.., m)``; the batching and the schedules
are :mod:`ship_autopilot.closed_loop`'s.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ship_autopilot import compiled as jit
from ship_sim import ore_carrier as oc


@lru_cache(maxsize=16)
def _hull_period_map(p: oc.OreCarrierParams) -> np.ndarray:
    """The hull's RK4 period map (:func:`ship_sim.ore_carrier.hull_period_map`), cached per parameter set."""
    return oc.hull_period_map(p)


def _servo_rk4(delta: np.ndarray, delta_ref: np.ndarray, h: float, substeps: int, inv_te: float, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """The steering gear's RK4 sub-steps over one period, as in ``oc.step``.

    ``delta' = clip((delta_ref - delta) / T_E, -rate, rate)`` with ``delta_ref`` held. Returns the
    rudder angle at each of the ``4 * substeps`` RK4 stages (shape ``(4 * substeps,) + delta.shape``,
    what the hull map :func:`_hull_period_map` takes) and the angle at the end of the period [rad].
    """
    mx, mn = np.maximum, np.minimum  # np.clip costs twice as much per call on small arrays
    stages = np.empty((4 * substeps,) + np.shape(delta))
    for s in range(substeps):
        j = 4 * s
        stages[j] = delta
        k1 = mn(mx((delta_ref - delta) * inv_te, -rate), rate)
        d = delta + (0.5 * h) * k1
        stages[j + 1] = d
        k2 = mn(mx((delta_ref - d) * inv_te, -rate), rate)
        d = delta + (0.5 * h) * k2
        stages[j + 2] = d
        k3 = mn(mx((delta_ref - d) * inv_te, -rate), rate)
        d = delta + h * k3
        stages[j + 3] = d
        k4 = mn(mx((delta_ref - d) * inv_te, -rate), rate)
        delta = delta + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    return stages, delta


@lru_cache(maxsize=16)
def _period_map(p: oc.OreCarrierParams) -> tuple[np.ndarray, float, float]:
    """One matrix for a whole control period of hull *and* servo, valid away from the servo's rate knee.

    The servo error ``e = delta_ref - delta`` alone fixes every RK4 stage offset of the servo
    (``delta_ref`` is held over the period). Where no stage reaches the rate limit
    (``|e| <= rate T_E``) each offset is ``c_j e``; where every stage is on it
    (``|e| >= rate (T_E + dt)``: the error shrinks by at most ``rate dt`` over the period) it is
    ``a_j sign(e)``. In both regions the period is linear in ``X = [xi, xi_dot, psi, delta, w, s]``
    with ``w = e`` (linear region, else 0) and ``s = sign(e)`` (saturated region, else 0):
    ``[xi, xi_dot, psi, delta, r_hull]_next = M @ X``, ``r_hull = K (xi + T3 xi_dot)``. The narrow
    band between (width ``rate dt``) falls back to :func:`_servo_rk4`.

    Returns
    -------
    M : ndarray, shape (5, 6)
    e_lin, e_sat : float
        Band edges [rad].
    """
    sg = p.steering
    G = _hull_period_map(p)
    h = p.sample_period / p.substeps
    inv_te, rate = 1.0 / sg.time_constant, sg.rate_limit
    e_lin = rate * sg.time_constant
    e_sat = rate * (sg.time_constant + p.sample_period) * (1.0 + 1e-9)
    c_st, c_end = _servo_rk4(np.zeros(1), np.ones(1), h, p.substeps, inv_te, np.inf)  # unit error, no limit
    a_st, a_end = _servo_rk4(np.zeros(1), np.full(1, 10.0 * e_sat), h, p.substeps, inv_te, rate)  # on the limit
    G_u = G[:, 3:-1]
    M = np.zeros((5, 6))
    M[:3, :3] = G[:, :3]
    M[:3, 3] = G_u.sum(axis=1)  # every stage carries delta itself
    M[:3, 4] = G_u @ c_st[:, 0]
    M[:3, 5] = G_u @ a_st[:, 0]
    M[3, 3], M[3, 4], M[3, 5] = 1.0, c_end[0], a_end[0]
    M[4] = p.K * (M[0] + p.T3 * M[1])
    return M, e_lin, e_sat


@lru_cache(maxsize=16)
def _loop_constants(p: oc.OreCarrierParams) -> tuple[np.ndarray, np.ndarray, jit.LoopConstants]:
    """``(M, G, constants)`` of the fast loop, shared by the reference and the compiled path (same values)."""
    sg = p.steering
    M, e_lin, e_sat = _period_map(p)
    c = jit.LoopConstants(
        angle_limit=sg.angle_limit, half_backlash=0.5 * sg.backlash, inv_te=1.0 / sg.time_constant, rate=sg.rate_limit,
        h=p.sample_period / p.substeps, substeps=int(p.substeps), e_lin=e_lin, knee_mid=0.5 * (e_lin + e_sat),
        knee_half_band=0.5 * (e_sat - e_lin), K=p.K, T3=p.T3,
    )
    return M, _hull_period_map(p), c


def _ordered_product(A: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``A @ X`` summed column by column in the order 0, 1, ... (``((A0 X0 + A1 X1) + A2 X2) + ...``).

    BLAS sums in an order (and with fused multiply-adds) of its kernel for the machine, so a
    matmul's last bits vary between machines. Numpy reduces the middle axis of the products in
    index order, the order the compiled loop sums in (``tests/test_compiled_loop.py`` holds the two
    to the same bits). ``A`` is ``(r, c)``, ``X`` is ``(c, m)``.
    """
    return (A[:, :, None] * X[None, :, :]).sum(axis=1)


def _initial(p: oc.OreCarrierParams, psi0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Initial ``[xi, xi_dot, psi, delta]`` (4, m), hull yaw rate and backlash output of the loop."""
    x0 = oc.initial_state(p, 0.0)
    z = np.zeros((4, psi0.size))
    z[0], z[1], z[2], z[3] = x0[oc.XI], x0[oc.XI_DOT], psi0, x0[oc.DELTA]
    return z, p.K * (z[0] + p.T3 * z[1]), np.full(psi0.size, x0[oc.DELTA_REF])


def run_reference(
    p: oc.OreCarrierParams,
    kp_f: np.ndarray,
    kd_f: np.ndarray,
    ref: np.ndarray,
    psi0: np.ndarray,
    r_d: np.ndarray,
    rate_ref: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """The fast loop on ``m`` flat members in numpy, the reference of :mod:`ship_autopilot.compiled`.

    ``ref`` (and ``rate_ref``, the feed-forward rate of a reference model [rad/s]) are
    ``(n + 1, 1)`` or ``(n + 1, m)`` [rad]. Numpy's per-call overhead dominates a population of 50,
    so a period costs about 30 array operations: eq. 4, the backlash, and one product with
    :func:`_period_map` (the exact RK4 stages of :func:`_servo_rk4` only in periods where some
    member is at the servo's rate knee).
    """
    n = r_d.size - 1
    m = kp_f.size
    M, G, c = _loop_constants(p)
    z, r_hull, delta_ref = _initial(p, psi0)
    X = np.zeros((6, m))  # rows: xi, xi_dot, psi, delta, w, s (see _period_map)
    X[:4] = z
    h, inv_te, rate, half_bl, lim = c.h, c.inv_te, c.rate, c.half_backlash, c.angle_limit
    nkp, nkd = -kp_f, -kd_f
    shift = np.pi - ref  # error = (psi - ref + pi) mod 2 pi - pi, wrapped to [-pi, pi)
    psi_kick = G[2, -1] * r_d  # r_d enters psi only, which feeds no other state: G_r = [0, 0, dt]
    mid, half_band = c.knee_mid, c.knee_half_band

    # time-major buffers: each period writes one contiguous row
    heading = np.empty((n + 1, m))
    yaw = np.empty((n + 1, m))
    rudder = np.empty((n + 1, m))
    cmd_out = np.empty((n + 1, m))
    two_pi, pi = 2.0 * np.pi, np.pi
    mx, mn = np.maximum, np.minimum  # np.clip costs twice as much per call on small arrays
    for k in range(n + 1):
        psi = X[2]
        r = r_hull + r_d[k]
        # eq. 4 as in pd_rudder_command: error wrapped to [-pi, pi), command clipped to the limit
        error = psi - ref[k]
        if np.abs(error).max() >= pi:  # fmod is the dearest operation here; wrap only when needed
            error = (psi + shift[k]) % two_pi - pi
        rate_error = r if rate_ref is None else r - rate_ref[k]
        command = mn(mx(nkp * error + nkd * rate_error, -lim), lim)
        heading[k] = psi
        yaw[k] = r
        rudder[k] = X[3]
        cmd_out[k] = command
        if k == n:
            break
        # oc.step: clip to the rudder limit (already within it), backlash once per period, RK4 sub-steps
        delta_ref = mn(mx(delta_ref, command - half_bl), command + half_bl)
        e = delta_ref - X[3]
        a = np.abs(e)
        if (np.abs(a - mid) < half_band).any():  # some member at the rate knee: exact stages
            stages, delta = _servo_rk4(X[3], delta_ref, h, c.substeps, inv_te, rate)
            X[:3] = _ordered_product(G[:, :-1], np.concatenate((X[:3], stages)))
            X[3] = delta
            r_hull = c.K * (X[0] + c.T3 * X[1])
        else:
            lin = a <= c.e_lin
            X[4] = e * lin
            sign = np.sign(e)
            X[5] = sign - sign * lin
            Y = _ordered_product(M, X)
            X[:4] = Y[:4]
            r_hull = Y[4]
        X[2] += psi_kick[k]

    return {"heading": heading.T, "yaw_rate": yaw.T, "rudder": rudder.T, "rudder_command": cmd_out.T}


def kernel_args(
    p: oc.OreCarrierParams,
    kp_f: np.ndarray,
    kd_f: np.ndarray,
    ref: np.ndarray,
    psi0: np.ndarray,
    r_d: np.ndarray,
    rate_ref: np.ndarray | None,
) -> tuple:
    """The loop arguments of the compiled kernels, as :func:`run_reference` takes them (``ref`` may have one
    column per group of members, see :func:`ship_autopilot.compiled.trajectory`)."""
    M, G, c = _loop_constants(p)
    z, r_hull, delta_ref = _initial(p, psi0)
    ref = np.ascontiguousarray(ref, dtype=float)
    rate = np.zeros((0, ref.shape[1])) if rate_ref is None else np.ascontiguousarray(rate_ref, dtype=float)
    if rate.shape[1] != ref.shape[1] or kp_f.size % ref.shape[1]:
        raise ValueError(f"expected rate_ref with the columns of ref, {ref.shape[1]}, dividing the {kp_f.size} members; found {rate.shape[1]}")
    r_d = np.ascontiguousarray(r_d, dtype=float)
    return (np.ascontiguousarray(-kp_f), np.ascontiguousarray(-kd_f), ref, np.pi - ref, rate, z, r_hull, delta_ref, r_d, G[2, -1] * r_d, tuple(map(tuple, M.tolist())), G, c)


def run_compiled(
    p: oc.OreCarrierParams,
    kp_f: np.ndarray,
    kd_f: np.ndarray,
    ref: np.ndarray,
    psi0: np.ndarray,
    r_d: np.ndarray,
    rate_ref: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """:func:`run_reference` through the numba kernel :func:`ship_autopilot.compiled.trajectory` (same bits, same layout)."""
    heading, yaw, rudder, cmd = jit.trajectory(*kernel_args(p, kp_f, kd_f, ref, psi0, r_d, rate_ref))
    return {"heading": heading.T, "yaw_rate": yaw.T, "rudder": rudder.T, "rudder_command": cmd.T}
