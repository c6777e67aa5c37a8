"""The tuner's closed loop compiled with numba: the numpy reference's floating-point operations, member by member.

:func:`ship_autopilot.fast_loop.run_reference` (numpy, the reference and the test oracle) advances a
population of PD loops one control period per Python iteration, about 30 array operations a
period; on 50 members that is numpy's per-call overhead, not arithmetic. The kernels here run
the same loop in machine code:

- :func:`trajectory` returns the sampled trajectories, like ``run_reference``;
- :func:`course_change_metrics` runs the course changes of :func:`ship_autopilot.objective.evaluate`
  and reduces each member's step response to its metrics (overshoot, rise and settling time,
  steady-state error, J of eq. 5, heading cost), storing of the trajectories only the heading
  turned from the old course (unwrapped as ``numpy.unwrap`` does): the turn's direction, which
  the metrics are measured in, is known only at the record's end (:mod:`ship_autopilot.metrics`).

**Same bits as the reference.** Every operation is the reference's, in the same order, on IEEE
doubles (numba without ``fastmath``: no fused multiply-add, no reassociation):

- the two decisions the reference takes for the whole population at once are taken for the whole
  population here too: the heading error is wrapped (``fmod``) in a period only when some member's
  error reaches pi, and the exact servo RK4 stages replace the period matrix only when some
  member is at the servo's rate knee;
- the period matrix products are the reference's ordered sums
  (:func:`ship_autopilot.fast_loop._ordered_product`, column 0 first; not BLAS);
- the time means of the metrics are sums in time order, as numpy reduces the reference's
  time-major arrays for two or more members. For a single member numpy sums pairwise, so there J
  and the heading cost agree to a few units in the last place (1e-15 relative), the steady-state
  error to 1e-15 rad, every other metric bit for bit.

``tests/test_compiled_loop.py`` checks trajectories, metrics, F and seeded GA runs against the reference.

**Compilation cache.** The kernels are compiled on first call and cached on disk (``cache=True``):
numba writes the cache next to this file, in ``ship_autopilot/__pycache__/`` (``*.nbi``,
``*.nbc``), or under ``$NUMBA_CACHE_DIR`` when that is set, or in the user-wide cache
(``~/.cache/numba/``) when the source tree is read-only; a later process loads the machine code
from there in about a second instead of compiling again (10-20 s). Where no location is writable
the kernels are compiled without a cache, once per process (:data:`CACHED` is then False); the
import never fails for it.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import numba
import numpy as np

#: whether every kernel has an on-disk cache (False: compiled once per process, see the module docstring)
CACHED = True


def _njit(fn: Callable) -> Callable:
    """``numba.njit(cache=True)``, or without a cache where numba finds no writable cache location.

    ``nogil``: a kernel releases the GIL, so a tuner in a worker thread (the autopilot's autotune) does not hold up
    the thread that steers.
    """
    global CACHED
    try:
        return numba.njit(cache=True, nogil=True)(fn)
    except RuntimeError:  # "cannot cache function ...: no locator available": compile per process instead
        CACHED = False
        return numba.njit(cache=False, nogil=True)(fn)


class LoopConstants(NamedTuple):
    """Scalars of the closed loop, computed once per vessel by ``fast_loop._loop_constants`` (both paths).

    Attributes
    ----------
    angle_limit : float
        Rudder (and command) limit [rad].
    half_backlash : float
        Half the backlash width [rad].
    inv_te, rate : float
        Servo ``1 / T_E`` [1/s] and rate limit [rad/s].
    h : float
        RK4 sub-step [s].
    substeps : int
        RK4 sub-steps per control period.
    e_lin, knee_mid, knee_half_band : float
        Servo error below which the period is linear in it; centre and half width of the band at
        the rate knee where the exact stages run [rad].
    K, T3 : float
        Nomoto gain [1/s] and time constant [s] (yaw rate ``K (xi + T3 xi_dot)``).
    """

    angle_limit: float
    half_backlash: float
    inv_te: float
    rate: float
    h: float
    substeps: int
    e_lin: float
    knee_mid: float
    knee_half_band: float
    K: float
    T3: float


@_njit
def _max(a: float, b: float) -> float:
    return a if (a >= b or a != a) else b  # np.maximum: NaN propagates


@_njit
def _min(a: float, b: float) -> float:
    return a if (a <= b or a != a) else b  # np.minimum


@_njit
def _sign(a: float) -> float:
    if a > 0.0:
        return 1.0
    if a < 0.0:
        return -1.0
    return 0.0 if a == 0.0 else a  # np.sign: 0 for +-0, NaN for NaN


@_njit
def _wrap(a: float) -> float:
    """``ship_base.units.wrap_to_pi``, ``(a + pi) % 2 pi - pi``, bit for bit; the remainder (fmod,
    the dearest operation of the loop) only where ``a + pi`` is outside [0, 2 pi), where it is the
    identity."""
    u = a + np.pi
    if 0.0 <= u < 2.0 * np.pi:
        return u - np.pi
    return u % (2.0 * np.pi) - np.pi


@_njit
def _sample(k, z, r_hull, r_d, ref, shift, rate_ref, nkp, nkd, c, r_out, command):
    """Eq. 4 at sample ``k`` for every member: yaw rate into ``r_out``, rudder command into ``command``.

    ``ref`` and ``shift = pi - ref`` have ``g`` columns, ``m`` a multiple of ``g``: member ``j``
    follows column ``j // (m // g)`` (one column for all, one per member, or one per course change
    of a population). ``rate_ref`` has the same columns, or no rows for no feed-forward.
    """
    m = nkp.size
    n_col = ref.shape[1]
    per_col = m // n_col
    pi = np.pi
    two_pi = 2.0 * np.pi
    # the reference wraps when max |error| >= pi, a max that is NaN (never >= pi) if any error is NaN
    wrap, nan = False, False
    for col in range(n_col):
        ref_k = ref[k, col]
        for j in range(col * per_col, (col + 1) * per_col):
            a = abs(z[2, j] - ref_k)
            if a >= pi:
                wrap = True
            elif a != a:
                nan = True
    wrap = wrap and not nan
    feed_forward = rate_ref.shape[0] > 0
    lim = c.angle_limit
    for col in range(n_col):
        ref_k, shift_k = ref[k, col], shift[k, col]
        rate_k = rate_ref[k, col] if feed_forward else 0.0
        for j in range(col * per_col, (col + 1) * per_col):
            if wrap:
                error = (z[2, j] + shift_k) % two_pi - pi
            else:
                error = z[2, j] - ref_k
            r = r_hull[j] + r_d[k]
            rate_error = r - rate_k if feed_forward else r
            command[j] = _min(_max(nkp[j] * error + nkd[j] * rate_error, -lim), lim)
            r_out[j] = r


@_njit
def _advance(z, r_hull, delta_ref, command, kick, M, G, c, e, stages):
    """One control period for every member: backlash, servo, hull, as ``fast_loop.run_reference``.

    ``z`` holds rows xi, xi_dot, psi, delta and is updated in place with ``r_hull`` and
    ``delta_ref``; ``kick`` is the period's disturbance term on psi [rad]; ``e`` and ``stages``
    are scratch.
    """
    m = command.size
    knee = False
    for j in range(m):
        d_ref = _min(_max(delta_ref[j], command[j] - c.half_backlash), command[j] + c.half_backlash)
        delta_ref[j] = d_ref
        e[j] = d_ref - z[3, j]
        if abs(abs(e[j]) - c.knee_mid) < c.knee_half_band:
            knee = True
    if knee:  # some member at the rate knee: the servo's own RK4 stages, the hull through G
        h, inv_te, rate = c.h, c.inv_te, c.rate
        n_in = G.shape[1] - 1  # z (3) and the stages; the last column, r_d's, is the kick
        for j in range(m):
            delta = z[3, j]
            d_ref = delta_ref[j]
            for s in range(c.substeps):
                i = 4 * s
                stages[i] = delta
                k1 = _min(_max((d_ref - delta) * inv_te, -rate), rate)
                d = delta + (0.5 * h) * k1
                stages[i + 1] = d
                k2 = _min(_max((d_ref - d) * inv_te, -rate), rate)
                d = delta + (0.5 * h) * k2
                stages[i + 2] = d
                k3 = _min(_max((d_ref - d) * inv_te, -rate), rate)
                d = delta + h * k3
                stages[i + 3] = d
                k4 = _min(_max((d_ref - d) * inv_te, -rate), rate)
                delta = delta + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
            x0, x1, x2 = z[0, j], z[1, j], z[2, j]
            for row in range(3):
                acc = G[row, 0] * x0
                acc += G[row, 1] * x1
                acc += G[row, 2] * x2
                for col in range(3, n_in):
                    acc += G[row, col] * stages[col - 3]
                z[row, j] = acc
            z[3, j] = delta
            r_hull[j] = c.K * (z[0, j] + c.T3 * z[1, j])
    else:  # hull and servo in one matrix product, X = [xi, xi_dot, psi, delta, w, s] (fast_loop._period_map)
        for j in range(m):
            ej = e[j]
            lin = 1.0 if abs(ej) <= c.e_lin else 0.0
            sg = _sign(ej)
            x = (z[0, j], z[1, j], z[2, j], z[3, j], ej * lin, sg - sg * lin)
            for row in range(5):
                Mr = M[row]
                acc = Mr[0] * x[0]
                acc += Mr[1] * x[1]
                acc += Mr[2] * x[2]
                acc += Mr[3] * x[3]
                acc += Mr[4] * x[4]
                acc += Mr[5] * x[5]
                if row < 4:
                    z[row, j] = acc
                else:
                    r_hull[j] = acc
    for j in range(m):
        z[2, j] += kick


@_njit
def trajectory(nkp, nkd, ref, shift, rate_ref, z, r_hull, delta_ref, r_d, psi_kick, M, G, c):
    """The closed loop over ``r_d.size`` samples, as ``fast_loop.run_reference``.

    Parameters
    ----------
    nkp, nkd : ndarray, shape (m,)
        Negated gains ``-kp``, ``-kd``.
    ref, shift, rate_ref : ndarray, shape (n + 1, g)
        Course reference [rad], ``pi - ref`` and the feed-forward rate [rad/s] (``rate_ref`` of
        shape (0, g): none); member ``j`` follows column ``j // (m // g)``.
    z : ndarray, shape (4, m)
        Initial xi, xi_dot, psi, delta (overwritten).
    r_hull, delta_ref : ndarray, shape (m,)
        Initial hull yaw rate [rad/s] and backlash output [rad] (overwritten).
    r_d, psi_kick : ndarray, shape (n + 1,)
        Disturbance r_d [rad/s] and its per-period term on psi [rad].
    M : tuple of 5 tuples of 6 float
        Period map ``fast_loop._period_map`` (values, not an array: the product loop then loads
        nothing that a store could alias, and vectorises).
    G : ndarray, shape (3, 3 + 4 substeps + 1)
        Hull RK4 map.
    c : LoopConstants

    Returns
    -------
    heading, yaw_rate, rudder, rudder_command : ndarray, shape (n + 1, m)
    """
    n = r_d.size - 1
    m = nkp.size
    heading = np.empty((n + 1, m))
    yaw = np.empty((n + 1, m))
    rudder = np.empty((n + 1, m))
    commands = np.empty((n + 1, m))
    r = np.empty(m)
    e = np.empty(m)
    stages = np.empty(4 * c.substeps)
    for k in range(n + 1):
        _sample(k, z, r_hull, r_d, ref, shift, rate_ref, nkp, nkd, c, r, commands[k])
        for j in range(m):
            heading[k, j] = z[2, j]
            yaw[k, j] = r[j]
            rudder[k, j] = z[3, j]
        if k == n:
            break
        _advance(z, r_hull, delta_ref, commands[k], psi_kick[k], M, G, c, e, stages)
    return heading, yaw, rudder, commands


@_njit
def _crossing(t, k, level, p0, p1):
    """Time the progress first reaches ``level`` at sample ``k`` (``p0`` the progress before it), as
    ``metrics._first_crossing``: linear interpolation from sample ``k - 1``."""
    if k == 0:
        return t[0] + 0.0 * (t[0] - t[0])
    frac = (level - p0) / (p1 - p0) if p1 > p0 else 0.0
    return t[k - 1] + frac * (t[k] - t[k - 1])


#: rows of the array :func:`course_change_metrics` returns
METRICS = ("overshoot", "rise_time", "settling_time", "steady_state_error", "energy_loss", "heading_cost", "bad")


@_njit
def _unwrap_step(dd: float) -> float:
    """The correction ``numpy.unwrap`` adds for a heading step ``dd`` [rad] (default period 2 pi), bit for bit."""
    if abs(dd) < np.pi:
        return 0.0
    ddmod = (dd + np.pi) % (2.0 * np.pi) - np.pi
    if ddmod == -np.pi and dd > 0.0:  # numpy takes +pi for a step of exactly +pi
        ddmod = np.pi
    return ddmod - dd


@_njit
def course_change_metrics(nkp, nkd, ref, shift, rate_ref, z, r_hull, delta_ref, r_d, psi_kick, M, G, c,
                          t, target, sign, abs_change, rise_low, rise_high, settling_band, tail, time_scale, c_rr, c_dd):
    """Step-response metrics of every member, as ``objective.evaluate`` takes them from ``metrics.step_metrics``.

    The loop is :func:`trajectory`'s; each sample adds to the member's running sums (J's yaw-rate
    and rudder terms, the heading cost) and stores only the heading turned from the old course,
    unwrapped as ``numpy.unwrap`` does. Which way the turn went is known only at the record's end
    (:mod:`ship_autopilot.metrics`: a half turn, or a ship that went the other way round), so the
    metrics measured on the turn are taken from that one stored row per member after the loop, in
    time order. A change from heading 0 commanded at t = 0 to ``target`` (per member) [rad];
    ``sign`` and ``abs_change`` are those of the change wrapped to [-pi, pi) [rad]. Definitions:
    :mod:`ship_autopilot.metrics`; ``rise_low, rise_high, settling_band`` fractions, ``tail`` [s],
    ``time_scale`` L/U [s], ``c_rr, c_dd`` the ratios a'_rr/a'_VV and a'_dd/a'_VV of eq. 5.

    Returns
    -------
    ndarray, shape (7, m)
        Rows :data:`METRICS`: raw overshoot [rad], rise time, settling time [s] (inf where never),
        steady-state error [rad], J, ``1/2 mean((psi - target)^2)``, and 1.0 where the heading
        left the finite numbers (the caller replaces that member's metrics; the others are then
        meaningless).
    """
    n = r_d.size - 1
    m = nkp.size
    r = np.empty(m)
    command = np.empty(m)
    e = np.empty(m)
    stages = np.empty(4 * c.substeps)
    pi = np.pi
    two_pi = 2.0 * np.pi
    turned = np.empty((n + 1, m))  # heading - start, continuous (metrics.step_metrics' ``turned``)
    psi_first = np.empty(m)
    wrap_first = np.empty(m)
    psi_prev = np.empty(m)
    correction = np.zeros(m)  # numpy.unwrap's running sum of corrections
    sum_r2 = np.zeros(m)
    sum_d2 = np.zeros(m)
    sum_h2 = np.zeros(m)
    bad = np.zeros(m, dtype=np.bool_)
    for k in range(n + 1):
        _sample(k, z, r_hull, r_d, ref, shift, rate_ref, nkp, nkd, c, r, command)
        for j in range(m):
            psi = z[2, j]
            if not np.isfinite(psi):
                bad[j] = True
            if k == 0:
                psi_first[j] = psi
                wrap_first[j] = _wrap(psi - 0.0)  # the first sample within half a turn of start = 0
                unwrapped = psi
            else:
                correction[j] += _unwrap_step(psi - psi_prev[j])
                unwrapped = psi + correction[j]
            psi_prev[j] = psi
            turned[k, j] = unwrapped - psi_first[j] + wrap_first[j]
            r_nd = r[j] * time_scale
            sum_r2[j] += r_nd * r_nd
            sum_d2[j] += z[3, j] * z[3, j]
            dh = psi - target[j]
            sum_h2[j] += dh * dh
        if k == n:
            break
        _advance(z, r_hull, delta_ref, command, psi_kick[k], M, G, c, e, stages)
    t_tail = t[n] - tail
    turn = np.empty(m)
    s = np.empty(m)
    band = np.empty(m)
    for j in range(m):
        change = sign[j] * abs_change[j]
        # the way the heading went (metrics.step_metrics): a half turn, or more than half a turn short
        if abs_change[j] > pi - 1e-9:
            other_way = turned[n, j] > 0.0
        else:
            other_way = sign[j] * turned[n, j] < abs_change[j] - pi
        turn[j] = change - two_pi * sign[j] if other_way else change
        s[j] = _sign(turn[j])
        band[j] = settling_band * abs(turn[j])
    # in time order, members side by side (independent sums, as in the loop above)
    overshoot = np.empty(m)
    p_prev = np.empty(m)
    t_lo = np.full(m, np.inf)
    t_hi = np.full(m, np.inf)
    last_out = np.full(m, -1)
    out_last = np.zeros(m, dtype=np.bool_)
    sum_e = np.zeros(m)
    sum_e2 = np.zeros(m)
    n_tail = 0
    for k in range(n + 1):
        in_tail = t[k] >= t_tail
        n_tail += in_tail
        for j in range(m):
            excess = turned[k, j] - turn[j]
            x = s[j] * excess
            if k == 0 or x > overshoot[j] or x != x:
                overshoot[j] = x
            if t_hi[j] == np.inf:  # the progress matters until it first reaches rise_high (and rise_low with it)
                progress = turned[k, j] / turn[j]
                if t_lo[j] == np.inf and progress >= rise_low:
                    t_lo[j] = _crossing(t, k, rise_low, p_prev[j], progress)
                if progress >= rise_high:
                    t_hi[j] = _crossing(t, k, rise_high, p_prev[j], progress)
                p_prev[j] = progress
            outside = abs(excess) > band[j]
            if outside:
                last_out[j] = k
            out_last[j] = outside
            error = _wrap(excess)  # psi - psi_r, the autopilot's heading error
            if in_tail:
                sum_e[j] += error
            sum_e2[j] += error * error
    out = np.empty((7, m))
    count = n + 1
    for j in range(m):
        out[0, j] = _max(0.0, overshoot[j])
        lo = t_lo[j] if rise_low > 0 else 0.0
        out[1, j] = t_hi[j] - lo if np.isfinite(t_hi[j]) else np.inf
        if out_last[j]:  # outside the band at the record's end
            out[2, j] = np.inf
        elif last_out[j] >= 0:
            out[2, j] = t[min(last_out[j] + 1, n)]
        else:
            out[2, j] = 0.0
        out[3, j] = sum_e[j] / n_tail
        out[4, j] = 0.5 * (sum_e2[j] / count) + c_rr * (sum_r2[j] / count) + c_dd * (sum_d2[j] / count)
        out[5, j] = 0.5 * (sum_h2[j] / count)
        out[6, j] = 1.0 if bad[j] else 0.0
    return out
