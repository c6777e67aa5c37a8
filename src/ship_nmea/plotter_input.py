"""The NMEA gateway's input, ROS-free: what each line from a chart plotter asks of the graph, counted and alarmed.

:class:`InputCore` takes one line at a time (HTC, APB, RMB, XTE; :func:`ship_nmea.parse.parse`
validates it) and answers with what the graph is asked to do: a :class:`HeadingOrder` (the console's
course in force) or a :class:`LegOrder` (a leg for the autopilot's track mode). The rules (which mode
steers, floods, the alarms per cause) are in :mod:`ship_nmea.gateway`'s docstring, beside the output.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Optional, Union

from ship_base.alarms import AlarmPanel, Level
from ship_base.geodesy import Datum
from ship_base.units import DEG, NMI
from ship_nmea.gateway import TWO_PI, GatewayConfig
from ship_nmea.parse import DEFAULT_TALKERS, parse
from ship_nmea.received import Apb, Cause, Htc, Rejection, Result, Rmb, Xte
from ship_nmea.values import NorthReference, SteeringMode

class InputCause(Enum):
    """Counted outcomes of an input line beside the parser's causes (:class:`ship_nmea.parse.Cause`)."""

    FLOOD = "more valid lines a second than the gateway acts on"
    NOT_TAKEN = "a valid sentence the gateway does not act on (a report, a magnetic reference, manual or rudder steering)"


#: Causes counted and not alarmed: ordinary traffic from a plotter (OpenCPN's autopilot output sends RMC beside APB/RMB/XTE).
QUIET_CAUSES = frozenset({Cause.UNSUPPORTED})


@dataclass(frozen=True)
class HeadingOrder:
    """An HTC's heading to steer [rad, 0..2 pi), true: for the console, as a user's setpoint."""

    course: float


@dataclass(frozen=True)
class LegOrder:
    """A leg for the track mode: from ``origin`` to ``destination`` ((north, east) [m] on the plant's plane).

    The plotter gives the destination (RMB's position) and the leg's direction (APB's bearing from
    origin to destination); the origin is put on that line :data:`LEG_BEHIND` beyond the ship's
    range to the destination, behind the ship: only the line matters to the track mode.
    """

    origin: tuple[float, float]
    destination: tuple[float, float]
    destination_id: str
    bearing: float  # [rad]


Order = Union[HeadingOrder, LegOrder]

#: How far the leg's origin lies behind the ship's range to the destination [m].
LEG_BEHIND = NMI
#: How far apart an APB and an RMB may come to make one leg [wall s].
PAIR_WINDOW = 5.0
#: A leg is the one sent before when its destination is within this [m] and its bearing within :data:`SAME_BEARING`.
SAME_POSITION = 1.0
SAME_BEARING = 0.01 * DEG


class InputCore:
    """What the plotter's lines ask of the graph (see the module docstring), counted and alarmed.

    Parameters
    ----------
    config : GatewayConfig
    datum : Datum
        Where the plant's plane lies: RMB's destination in latitude and longitude to (north, east).
    talkers : frozenset of str
        Talkers listened to (:data:`ship_nmea.parse.DEFAULT_TALKERS`).
    """

    def __init__(self, config: GatewayConfig, datum: Datum, talkers: frozenset[str] = DEFAULT_TALKERS):
        self.config = config
        self.datum = datum
        self.talkers = talkers
        self.panel = AlarmPanel("nmea")
        self.accepted = 0
        self.counts: dict[str, int] = {}  # cause name (lower case) -> lines
        self.track = True  # track mode (APB/RMB steer) or heading mode (after an HTC heading order)
        self.pending: Optional[Order] = None
        self.sent: dict[str, int] = {"heading": 0, "leg": 0}
        self._last_order_wall = -math.inf
        self._last_leg: Optional[LegOrder] = None
        self._last_heading: Optional[float] = None
        self._rmb: Optional[tuple[Rmb, float]] = None
        self._apb: Optional[tuple[Apb, float]] = None
        self._last_track_input = -math.inf
        self._rate: dict[object, tuple[int, int]] = {}  # peer -> (wall second, valid lines in it)
        self._last_rejected: dict[str, float] = {}  # cause -> sim time of its last rejection
        self._ned_cache: tuple[tuple[float, float], tuple[float, float]] = ((math.nan, math.nan), (0.0, 0.0))

    # ---- counting ------------------------------------------------------------------------
    def _count(self, cause: Union[Cause, InputCause], detail: str, t: float) -> None:
        name = cause.name.lower()
        n = self.counts.get(name, 0) + 1
        self.counts[name] = n
        if cause in QUIET_CAUSES:
            return
        self.panel.raise_(f"rejected_input/{name}", f"{n} line(s): {cause.value}; last: {detail[:80]}", Level.WARN, count=n)
        self._last_rejected[name] = t

    @property
    def rejected(self) -> int:
        return sum(self.counts.values())

    # ---- lines ---------------------------------------------------------------------------
    def overlong(self, size: int, now: float, t: float) -> None:
        """A line the reader gave up on (more than 82 characters before its end): counted, its bytes never parsed."""
        self._count(Cause.OVERLONG, f"{size} bytes or more before a line end", t)

    def line(self, raw: bytes, now: float, t: float, peer: object = None) -> None:
        """One line as received (its ``<CR><LF>`` optional) at wall time ``now`` [s], sim time ``t`` [s], from ``peer``."""
        result = parse(raw, self.talkers)
        if isinstance(result, Rejection):
            self._count(result.cause, result.detail, t)
            return
        second, n = self._rate.get(peer, (-1, 0))
        n = n + 1 if second == int(now) else 1
        self._rate[peer] = (int(now), n)
        if n > self.config.max_lines_per_second:
            self._count(InputCause.FLOOD, f"{n} valid lines within a second from one peer (limit {self.config.max_lines_per_second})", t)
            return
        reason = self._take(result, now)
        if reason:
            self._count(InputCause.NOT_TAKEN, reason, t)
        else:
            self.accepted += 1

    def _take(self, s: Result, now: float) -> Optional[str]:
        """Act on a valid sentence; a reason if it is not acted on."""
        if isinstance(s, Htc):
            return self._htc(s)
        self._last_track_input = now
        if isinstance(s, Xte):
            return None  # the track mode measures its own cross-track error from the ship's position
        if isinstance(s, Apb):
            if s.bearing_origin_reference == NorthReference.MAGNETIC:
                return "APB bearing origin to destination is magnetic (the bridge has no magnetic variation)"
            self._apb = (s, now)
        elif isinstance(s, Rmb):
            self._rmb = (s, now)
        self._leg(now)
        return None

    def _htc(self, s: Htc) -> Optional[str]:
        c = s.control
        if s.command is False:
            return "HTC is a report (R), not a command"
        if c.steering_mode == SteeringMode.TRACK:
            self.track = True
            self._last_leg = None  # the next APB/RMB leg is sent, even the one sent before
            return None
        if c.steering_mode in (SteeringMode.MANUAL, SteeringMode.RUDDER):
            return f"HTC steering mode {c.steering_mode.value}: rudder orders are the helmsman's"
        if c.heading_to_steer is None:
            return "HTC has no heading to steer"
        if c.heading_reference == NorthReference.MAGNETIC:
            return "HTC heading to steer is magnetic (the bridge has no magnetic variation)"
        course = c.heading_to_steer % TWO_PI
        self.track = False
        if self._last_heading is None or abs(math.remainder(course - self._last_heading, TWO_PI)) > 1e-9:
            self._last_heading = course
            self.pending = HeadingOrder(course)
        return None

    def announced(self, course: float) -> None:
        """The autopilot announced the course it steers: an HTC of the last heading ordered is a new order again."""
        if self._last_heading is not None and abs(math.remainder(course - self._last_heading, TWO_PI)) > 1e-6:
            self._last_heading = None

    def _leg(self, now: float) -> None:
        if not (self.track and self._apb and self._rmb):
            return
        (apb, t_apb), (rmb, t_rmb) = self._apb, self._rmb
        if apb.destination_id != rmb.destination_id or abs(t_apb - t_rmb) > PAIR_WINDOW:
            return
        dest = self._ned(rmb.destination_lat_deg, rmb.destination_lon_deg)
        b = apb.bearing_origin_to_destination
        back = rmb.range_to_destination + LEG_BEHIND
        leg = LegOrder((dest[0] - back * math.cos(b), dest[1] - back * math.sin(b)), dest, rmb.destination_id, b)
        last = self._last_leg
        if (last is not None and last.destination_id == leg.destination_id
                and math.dist(last.destination, dest) <= SAME_POSITION and abs(math.remainder(last.bearing - b, TWO_PI)) <= SAME_BEARING):
            return
        self._last_leg = self.pending = leg

    def _ned(self, lat: float, lon: float) -> tuple[float, float]:
        """The datum's (north, east) of a position (pymap3d, some 0.4 ms: kept for the destination repeated)."""
        if self._ned_cache[0] != (lat, lon):
            self._ned_cache = ((lat, lon), self.datum.to_ned(lat, lon))
        return self._ned_cache[1]

    # ---- time ----------------------------------------------------------------------------
    def tick(self, now: float, t: float) -> None:
        """Time passed (wall ``now``, sim ``t`` [s]): the rejection alarms' clearing, the watch on the plotter's route input."""
        cfg = self.config
        for name, last in list(self._last_rejected.items()):
            if t - last >= cfg.rejected_clear:
                self.panel.clear(f"rejected_input/{name}", f"no such line for {cfg.rejected_clear:g} s ({self.counts[name]} in all)")
                del self._last_rejected[name]
        if self._last_leg is not None and self.track and now - self._last_track_input > cfg.track_input_timeout:
            self.panel.raise_("track_input_lost", f"no APB, RMB or XTE for {cfg.track_input_timeout:g} s: the autopilot holds the "
                              f"leg to {self._last_leg.destination_id!r}", Level.WARN)
        elif self.panel.is_active("track_input_lost"):
            self.panel.clear("track_input_lost", "the plotter's route sentences are back" if self.track else "heading mode")

    def take(self, now: float) -> Optional[Order]:
        """The order to pass on at wall time ``now``, at most one per ``order_interval`` (None: nothing, or not yet)."""
        if self.pending is None or now - self._last_order_wall < self.config.order_interval:
            return None
        order, self.pending = self.pending, None
        self._last_order_wall = now
        self.sent["leg" if isinstance(order, LegOrder) else "heading"] += 1
        return order

    def stats(self) -> dict:
        """Counts for the gateway's summary."""
        return {"accepted": self.accepted, "rejected": dict(sorted(self.counts.items())), "orders_sent": dict(self.sent),
                "mode": "track" if self.track else "heading"}
