"""Track control, ROS-free: a route of waypoints, (integral) line-of-sight guidance, wheel-over, track alarms.

The third mode of an autopilot after heading and course control (IMO MSC.74(69) Annex 2, IEC
62065): the ship follows the straight legs between waypoints. Guidance is Fossen's integral
line-of-sight law (Fossen 2021, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd
ed., ch. 12, path following of straight-line paths: LOS and integral LOS; Børhaug, Pavlov &
Pettersen 2008, "Integral LOS control for path following of underactuated marine surface vessels
in the presence of constant ocean currents", 47th IEEE CDC)::

    chi_d   = alpha_k - atan((e + kappa e_int) / Delta)
    e_int'  = Delta e / (Delta^2 + (e + kappa e_int)^2)

**Sign conventions** (Fossen's): alpha_k = atan2(dE, dN) is the leg's direction, clockwise from
north; the along-track distance s runs from the leg's start towards its end; the cross-track error
e is positive to *starboard* of the leg (to the right, looking along it: a ship east of a
north-going leg has e > 0). A ship to starboard is steered to port (chi_d < alpha_k), so the law
has a minus sign. The integral state e_int has the unit of time [s] (the rate above is
dimensionless), so kappa is a speed [m/s] and ``kappa e_int`` the integral's offset in metres;
``kappa = 0`` is plain LOS. The rate saturates (it is bounded for any e), so e_int does not wind up
while the ship is far off track.

Linearised about the track for a ship whose course over ground follows chi_d at speed U, e'' +
(U/Delta) e' + (U kappa/Delta^2) e = 0 (our derivation, not the book's): critically damped at
kappa = U/4, with the integral time ~ Delta/sqrt(U kappa).

**Course, not heading.** The output is the course over ground to make good. The autopilot
(:mod:`ship_autopilot.core`) steers it as a heading, the integral taking up the drift: with plain
LOS this leaves a steady cross-track error in a cross current (e = Delta V_c/sqrt(U^2 - V_c^2) for
a current V_c across the leg), which the integral removes. :func:`heading_setpoint` would instead
subtract the measured crab angle (course over ground minus heading); the sway's wave-frequency part
would then ride on the heading order unless filtered first, so the graph does not use it.

**Wheel-over.** For a course change dchi at the waypoint ending leg k, the ship turning at a rate
r_turn at speed U runs on a circle of radius R = U/r_turn tangent to both legs, whose tangent point
lies R tan(|dchi|/2) before the waypoint; the rudder must be put over U t_lag earlier still (the
ship's reaction lag), so the wheel-over point is ``d_wo = R tan(|dchi|/2) + U t_lag`` before the
waypoint along the incoming leg (:func:`wheel_over_distance`). The next leg becomes active when
the along-track distance to the waypoint falls to d_wo. U is the measured speed over ground.
**The turn** is radius-controlled: from wheel-over the course setpoint is the new leg's course,
which the autopilot's rate-limited reference turns to at r_turn, until the ship is within the
cross-track limit of the new leg or its course within the course-difference limit of the leg's,
when LOS takes over. With LOS through the turn instead, the large cross-track error at wheel-over
(up to d_wo sin|dchi|) made LOS approach the new line slowly and obliquely: the cruise ship ended
its 90 deg turns 50-110 m beyond the line and limit-cycled with a 400-600 m lookahead (measured).

**Alarms** (IEC 62065, names in the project's style): ``cross_track`` (|e| above its limit),
``course_difference`` (|cog - chi_d| above its limit), ``wheel_over_pre_warning`` (a settable time
before the wheel-over point), ``end_of_track`` (WARN a settable time before the last waypoint,
ERROR once it is passed). They go on an :class:`ship_base.alarms.AlarmPanel` (``/diagnostics``, as
the autopilot's others) and are mirrored as flags in each :class:`TrackDecision`. During a turn
(from wheel-over) ``cross_track`` and ``course_difference`` are not raised until their quantity
first comes within its limit, or the turn ends, at most for the planned turn time plus a margin:
the course setpoint steps at wheel-over by design, and the ship is off the new leg's extension
until the turn is done.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ship_base.alarms import AlarmPanel, Level
from ship_base.config import setting
from ship_base.units import DEG, DEG_PER_MIN, wrap_to_pi
from ship_sim.route import Leg, Route, TrackError, cross_track  # noqa: F401  (the route's geometry, re-exported)

TWO_PI = 2.0 * math.pi
#: The integral acts only within this fraction of the lookahead distance of the leg (conditional integration).
INTEGRAL_BAND = 0.25


class TrackAlarm:
    """Names of the track-control alarms (in ``/diagnostics``: ``<node>/<name>``)."""

    CROSS_TRACK = "cross_track"
    COURSE_DIFFERENCE = "course_difference"
    WHEEL_OVER_PRE_WARNING = "wheel_over_pre_warning"
    END_OF_TRACK = "end_of_track"


# ---- guidance laws -------------------------------------------------------------------------
def los_course(alpha, e, lookahead: float, kappa: float = 0.0, e_int=0.0):
    """Desired course of (integral) LOS: ``chi_d = alpha - atan((e + kappa e_int) / Delta)``.

    Parameters
    ----------
    alpha : float or ndarray
        Path angle [rad].
    e : float or ndarray
        Cross-track error [m], positive to starboard.
    lookahead : float
        Delta [m], > 0.
    kappa : float
        Integral gain [m/s]; 0 for plain LOS.
    e_int : float or ndarray
        Integral state [s].

    Returns
    -------
    float or ndarray
        chi_d [rad, 0..2 pi).
    """
    return (alpha - np.arctan((e + kappa * e_int) / lookahead)) % TWO_PI


def ilos_rate(e, e_int, lookahead: float, kappa: float):
    """Rate of the ILOS integral state, ``Delta e / (Delta^2 + (e + kappa e_int)^2)`` (Børhaug et al. 2008).

    Dimensionless (e_int is in s); bounded for any e, which is what keeps the integral from
    winding up far off track.
    """
    return lookahead * e / (lookahead**2 + (e + kappa * e_int) ** 2)


def wheel_over_distance(course_change: float, speed: float, turn_rate: float, lag: float = 0.0) -> float:
    """Distance of the wheel-over point before a waypoint: ``R tan(|dchi|/2) + U t_lag``, ``R = U / r_turn``.

    Parameters
    ----------
    course_change : float
        dchi at the waypoint [rad], ``|dchi| < pi``.
    speed : float
        U [m/s], >= 0.
    turn_rate : float
        r_turn, the rate of turn the turn is sailed at [rad/s], > 0.
    lag : float
        t_lag, the ship's reaction lag [s], >= 0.

    Returns
    -------
    float
        d_wo [m].
    """
    if not abs(course_change) < math.pi:
        raise TrackError(f"wheel-over: expected a course change below 180 deg, found {math.degrees(course_change):g} deg")
    if not (math.isfinite(speed) and speed >= 0.0):
        raise TrackError(f"wheel-over: expected a speed >= 0 m/s, found {speed!r}")
    if not (math.isfinite(turn_rate) and turn_rate > 0.0):
        raise TrackError(f"wheel-over: expected a positive rate of turn in rad/s, found {turn_rate!r}")
    if not (math.isfinite(lag) and lag >= 0.0):
        raise TrackError(f"wheel-over: expected a lag >= 0 s, found {lag!r}")
    return speed / turn_rate * math.tan(0.5 * abs(course_change)) + speed * lag


def planned_path(route: Route, speed: float, turn_rate: float, spacing: float = 5.0) -> np.ndarray:
    """The track as planned: the legs joined by circular turns of radius R = U / r_turn, sampled.

    Each turn is the circle tangent to both legs (its tangent points R tan(|dchi|/2) either side of
    the waypoint); the path is what a ship turning at ``turn_rate`` [rad/s] at ``speed`` [m/s]
    sails, and the reference for a turn's excursion (the corner itself lies R (1/cos(dchi/2) - 1)
    outside it: 497 m for a 90 deg turn at R = 1.2 km). Returns (n, 2) (north, east) points [m] at
    most ``spacing`` [m] apart.
    """
    radius = speed / turn_rate
    pieces: list[np.ndarray] = []
    start = np.asarray(route.legs[0].start, dtype=float)
    for k, leg in enumerate(route.legs):
        u = np.array([math.cos(leg.alpha), math.sin(leg.alpha)])
        turn = route.turn(k)
        t = radius * math.tan(0.5 * abs(turn))
        end = np.asarray(leg.end, dtype=float) - t * u
        n = max(2, int(math.ceil(np.linalg.norm(end - start) / spacing)) + 1)
        pieces.append(start + np.linspace(0.0, 1.0, n)[:, None] * (end - start))
        if turn == 0.0:
            break
        sign = math.copysign(1.0, turn)  # + starboard: the centre lies to the right of the leg
        centre = end + sign * radius * np.array([-math.sin(leg.alpha), math.cos(leg.alpha)])
        theta0 = math.atan2(end[1] - centre[1], end[0] - centre[0])
        m = max(2, int(math.ceil(radius * abs(turn) / spacing)) + 1)
        theta = theta0 + sign * np.linspace(0.0, abs(turn), m)
        pieces.append(centre + radius * np.stack([np.cos(theta), np.sin(theta)], axis=1))
        start = np.asarray(leg.end, dtype=float) + t * np.array([math.cos(route.legs[k + 1].alpha), math.sin(route.legs[k + 1].alpha)])
    return np.concatenate(pieces)


def heading_setpoint(course_setpoint: float, cog: float, heading: float) -> float:
    """Heading to steer for a course over ground: ``psi_d = chi_d - beta``, beta = cog - heading measured.

    The crab angle beta (drift in a current plus sideslip) is taken as measured now and held: at
    the next sample a heading error of the autopilot shows up as a course error, which LOS and its
    integral correct. Returns psi_d [rad, 0..2 pi).
    """
    return (course_setpoint - float(wrap_to_pi(cog - heading))) % TWO_PI


# ---- settings ------------------------------------------------------------------------------
@dataclass(frozen=True)
class LosParams:
    """Guidance and waypoint switching.

    Attributes
    ----------
    lookahead : float
        Delta [m], > 0 (YAML ``lookahead_m``); typically a few ship lengths.
    integral_gain : float
        kappa [m/s], >= 0 (YAML ``integral_gain_m_s``); 0 for plain LOS. Critically damped near U/4.
    turn_rate : float
        r_turn, the rate of turn the turns are planned and sailed at [rad/s] (YAML
        ``turn_rate_deg_min``, e.g. 20 deg/min for the cruise ship).
    wheel_over_lag : float
        t_lag [s], >= 0 (YAML ``wheel_over_lag_s``): the ship's reaction time, rudder to turn.
    """

    lookahead: float = setting("lookahead_m", lo=0.0, hi=1e5, lo_open=True, expect="a lookahead distance in m")
    integral_gain: float = setting("integral_gain_m_s", lo=0.0, hi=100.0, expect="an integral gain in m/s (0: plain LOS)")
    turn_rate: float = setting("turn_rate_deg_min", scale=DEG_PER_MIN, lo=0.0, hi=500.0, lo_open=True,
                               expect="a planned rate of turn in deg/min")
    wheel_over_lag: float = setting("wheel_over_lag_s", lo=0.0, hi=600.0, expect="a reaction lag in s", default=0.0)

    def __post_init__(self) -> None:
        _check("lookahead", self.lookahead, "a positive distance in m", positive=True)
        _check("integral_gain", self.integral_gain, "a gain >= 0 m/s")
        _check("turn_rate", self.turn_rate, "a positive rate of turn in rad/s", positive=True)
        _check("wheel_over_lag", self.wheel_over_lag, "a lag >= 0 s")


@dataclass(frozen=True)
class TrackLimits:
    """Track-control alarm limits.

    Attributes
    ----------
    cross_track : float
        |e| above which ``cross_track`` is raised [m] (YAML ``cross_track_limit_m``).
    course_difference : float
        |cog - chi_d| above which ``course_difference`` is raised [rad] (YAML ``course_difference_limit_deg``).
    wheel_over_warning : float
        Time before the wheel-over point at which ``wheel_over_pre_warning`` is raised [s].
    end_of_track_warning : float
        Time before the last waypoint at which ``end_of_track`` is raised (WARN) [s].
    turn_margin : float
        Seconds beyond the planned turn time (|dchi|/r_turn + t_lag) for which a turn may keep
        ``cross_track`` and ``course_difference`` down [s].
    """

    cross_track: float = setting("cross_track_limit_m", lo=0.0, hi=1e4, lo_open=True, expect="a cross-track limit in m", default=100.0)
    course_difference: float = setting("course_difference_limit_deg", scale=DEG, lo=0.0, hi=90.0, lo_open=True,
                                       expect="a course-difference limit in deg", default=10.0 * DEG)
    wheel_over_warning: float = setting("wheel_over_warning_s", lo=0.0, hi=3600.0, expect="a pre-warning time in s", default=60.0)
    end_of_track_warning: float = setting("end_of_track_warning_s", lo=0.0, hi=3600.0, expect="a warning time in s", default=120.0)
    turn_margin: float = setting("turn_margin_s", lo=0.0, hi=3600.0, expect="a time in s", default=120.0)

    def __post_init__(self) -> None:
        _check("cross_track", self.cross_track, "a positive limit in m", positive=True)
        _check("course_difference", self.course_difference, "a positive limit in rad", positive=True)
        _check("wheel_over_warning", self.wheel_over_warning, "a time >= 0 s")
        _check("end_of_track_warning", self.end_of_track_warning, "a time >= 0 s")
        _check("turn_margin", self.turn_margin, "a time >= 0 s")


def _check(name: str, value: float, expect: str, positive: bool = False) -> None:
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not (number and math.isfinite(value) and (value > 0 if positive else value >= 0)):
        raise TrackError(f"{name}: expected {expect}, found {value!r}")


def check_route(route: Route, params: LosParams, speed: float) -> None:
    """Whether the route can be sailed at ``speed`` [m/s]: each wheel-over point lies on its incoming leg,
    after the previous turn has ended (its circle's tangent point on that leg).

    Raises
    ------
    TrackError
        Naming the waypoint, the distances and the leg length.
    """
    for k in range(route.n_legs - 1):
        d_wo = wheel_over_distance(route.turn(k), speed, params.turn_rate, params.wheel_over_lag)
        previous = 0.0 if k == 0 else speed / params.turn_rate * math.tan(0.5 * abs(route.turn(k - 1)))
        if d_wo + previous > route.leg(k).length:
            raise TrackError(f"route: the turn at waypoint {k + 1} needs {d_wo:.0f} m before it (wheel-over at {speed:g} m/s) "
                             f"and the turn before {previous:.0f} m after waypoint {k}; expected at most the leg's "
                             f"{route.leg(k).length:.0f} m")


# ---- the pilot -----------------------------------------------------------------------------
@dataclass(frozen=True)
class TrackDecision:
    """What track control decided at one update.

    Attributes
    ----------
    leg : int
        Active leg.
    course_setpoint : float
        chi_d, the course over ground to make good [rad, 0..2 pi).
    cross_track : float
        e to the active leg [m], positive to starboard.
    along_track_to_wp : float
        Along-track distance still to go to the leg's end waypoint [m] (negative once past it).
    e_int : float
        Integral state used in this course_setpoint [s].
    wheel_over_distance : float or None
        d_wo before the leg's end waypoint [m]; None on the last leg (no turn).
    switched : bool
        The leg changed at this update (wheel-over).
    finished : bool
        The last waypoint is passed: the last leg's course is held.
    cross_track_alarm, course_difference_alarm, wheel_over_pre_warning, end_of_track : bool
        The alarms active after this update (as on the panel).
    """

    leg: int
    course_setpoint: float
    cross_track: float
    along_track_to_wp: float
    e_int: float
    wheel_over_distance: Optional[float]
    switched: bool
    finished: bool
    cross_track_alarm: bool
    course_difference_alarm: bool
    wheel_over_pre_warning: bool
    end_of_track: bool


class TrackPilot:
    """Track control between messages: fed positions, returns course setpoints and alarms (no ROS, no wall clock).

    Parameters
    ----------
    route : Route
    params : LosParams
    limits : TrackLimits
    panel : AlarmPanel, optional
        Where the alarms go; a new ``AlarmPanel("autopilot")`` by default (track control is a mode
        of the autopilot).

    Notes
    -----
    The integral state is reset to 0 on a leg change: it estimates the part of the current (and of
    any crab not compensated) *across the leg*, which after a course change dchi is a different
    component, up to the opposite sign; carried over it would push the ship off the new leg.
    It then integrates only once the turn is over (the ship first within the cross-track limit of
    the new leg, or the turn's time is up): integrated through the turn, the large cross-track error
    of the approach wound it up, and on the ore carrier and the cruise ship the next leg then
    overshot by more than plain LOS's steady error (measured: leg RMS 60-110 m against 25-60 m).
    """

    def __init__(self, route: Route, params: LosParams, limits: TrackLimits = TrackLimits(), panel: Optional[AlarmPanel] = None):
        self.route = route
        self.params = params
        self.limits = limits
        self.panel = panel if panel is not None else AlarmPanel("autopilot")
        self.leg = 0
        self.e_int = 0.0
        self.finished = False
        self._suppressed: set[str] = set()
        self._turn_until = -math.inf

    @property
    def turning(self) -> bool:
        """In a turn: from wheel-over until the ship is first within the cross-track limit of the new leg
        (or the turn's time is up); the course setpoint is then the new leg's course."""
        return TrackAlarm.CROSS_TRACK in self._suppressed

    def update(self, t_s: float, north: float, east: float, cog: float, sog: float, dt_s: float) -> TrackDecision:
        """One sample: position [m], course [rad] and speed [m/s] over ground at sim time ``t_s`` [s].

        ``dt_s`` [s] is the time the integral state is advanced by after this sample's setpoint
        (the control period). At most one leg switch per update.
        """
        for name, value in (("t_s", t_s), ("north", north), ("east", east), ("cog", cog), ("sog", sog), ("dt_s", dt_s)):
            if not math.isfinite(value):
                raise TrackError(f"track update: expected a finite {name}, found {value!r}")
        if sog < 0.0 or dt_s < 0.0:
            raise TrackError(f"track update: expected sog >= 0 m/s and dt_s >= 0 s, found sog={sog!r}, dt_s={dt_s!r}")
        p, lim = self.params, self.limits
        last = self.route.n_legs - 1
        leg = self.route.leg(self.leg)
        s, e = cross_track(leg, north, east)
        to_go = leg.length - s
        d_wo = None if self.leg == last else wheel_over_distance(self.route.turn(self.leg), sog, p.turn_rate, p.wheel_over_lag)
        switched = False
        if d_wo is not None and to_go <= d_wo:
            turn = self.route.turn(self.leg)
            self.leg += 1
            self.e_int = 0.0
            switched = True
            self._suppressed = {TrackAlarm.CROSS_TRACK, TrackAlarm.COURSE_DIFFERENCE}
            self._turn_until = t_s + abs(turn) / p.turn_rate + p.wheel_over_lag + lim.turn_margin
            self.panel.clear(TrackAlarm.WHEEL_OVER_PRE_WARNING, f"wheel over: turn {math.degrees(turn):+.0f} deg to leg {self.leg}")
            leg = self.route.leg(self.leg)
            s, e = cross_track(leg, north, east)
            to_go = leg.length - s
            d_wo = None if self.leg == last else wheel_over_distance(self.route.turn(self.leg), sog, p.turn_rate, p.wheel_over_lag)
        if self.leg == last and to_go <= 0.0:
            self.finished = True  # latched: the track is over even if the ship falls back behind the waypoint
        e_int = self.e_int
        if self.turning and abs(wrap_to_pi(cog - leg.alpha)) <= lim.course_difference:
            self._suppressed.clear()  # the turn is done once the course is the leg's: guidance onto its line from here
        turning = self.turning
        if self.finished:
            chi_d = leg.alpha % TWO_PI  # hold the last leg's course; no more guidance to a line that has ended
        elif turning:
            chi_d = leg.alpha % TWO_PI  # the turn: the new leg's course, which the reference turns to at the planned rate
        else:
            chi_d = float(los_course(leg.alpha, e, p.lookahead, p.integral_gain, e_int))
            if p.integral_gain > 0.0 and abs(e) < INTEGRAL_BAND * p.lookahead:
                self.e_int = e_int + dt_s * float(ilos_rate(e, e_int, p.lookahead, p.integral_gain))
        self._alarms(t_s, e, float(wrap_to_pi(cog - chi_d)), to_go, d_wo, sog)
        active = self.panel.is_active
        return TrackDecision(self.leg, chi_d, float(e), float(to_go), e_int, d_wo, switched, self.finished,
                             active(TrackAlarm.CROSS_TRACK), active(TrackAlarm.COURSE_DIFFERENCE),
                             active(TrackAlarm.WHEEL_OVER_PRE_WARNING), active(TrackAlarm.END_OF_TRACK))

    def _alarms(self, t_s: float, e: float, course_error: float, to_go: float, d_wo: Optional[float], sog: float) -> None:
        lim, panel = self.limits, self.panel
        if t_s > self._turn_until:
            self._suppressed.clear()
        self._limit_alarm(TrackAlarm.CROSS_TRACK, abs(e) > lim.cross_track,
                          f"cross-track error {e:+.0f} m beyond {lim.cross_track:.0f} m",
                          error_m=f"{e:.1f}", limit_m=f"{lim.cross_track:.1f}")
        err_deg, lim_deg = math.degrees(course_error), math.degrees(lim.course_difference)
        self._limit_alarm(TrackAlarm.COURSE_DIFFERENCE, abs(course_error) > lim.course_difference,
                          f"course over ground {err_deg:+.1f} deg off the track course",
                          error_deg=f"{err_deg:.2f}", limit_deg=f"{lim_deg:.1f}")
        if d_wo is not None and sog > 0.0 and (to_go - d_wo) / sog <= lim.wheel_over_warning:
            panel.raise_(TrackAlarm.WHEEL_OVER_PRE_WARNING, f"wheel over for leg {self.leg + 1} in {(to_go - d_wo) / sog:.0f} s",
                         Level.WARN, leg=self.leg + 1)
        if self.finished:
            panel.raise_(TrackAlarm.END_OF_TRACK, "last waypoint passed: holding the last leg's course", Level.ERROR)
        elif d_wo is None and sog > 0.0 and to_go / sog <= lim.end_of_track_warning:
            panel.raise_(TrackAlarm.END_OF_TRACK, f"end of track in {to_go / sog:.0f} s", Level.WARN)

    def _limit_alarm(self, name: str, beyond: bool, message: str, **values: object) -> None:
        if not beyond:
            self._suppressed.discard(name)  # the turn is over for this quantity once it is first within its limit
            self.panel.clear(name, "back within the limit")
        elif name not in self._suppressed:
            self.panel.raise_(name, message, Level.WARN, **values)
