"""The NMEA gateway's rules, ROS-free: which sentences go out at which state, what each input line does, the alerts.

The gateway node (:mod:`ship_bridge.nmea_gateway`) is plumbing around three objects of this module:

* :func:`sentences_at`: the output for one state of the ship at sim time ``t``. Rates are in sim
  time: a sentence goes out at every state whose stamp is a multiple of its period
  (:class:`GatewayConfig`), so a run's stream is the same at any real-time factor, and its lines
  follow the states in order. Per state the lines go out in a fixed order, the position group (ZDA,
  GGA, RMC, VTG) first, so a reader can tell the time of the lines that carry none (HDT, ROT...).
* :class:`ship_nmea.plotter_input.InputCore` (its own module): one line at a time from a chart plotter (HTC, APB, RMB, XTE;
  :func:`ship_nmea.parse.parse` validates it) to what the graph is asked to do: a
  :class:`HeadingOrder` (the console's course in force) or a :class:`LegOrder` (a leg for the
  autopilot's track mode). Every line is counted once, as accepted or under its cause, and the
  first rejection of each cause raises ``rejected_input/<cause>`` on the gateway's alarm panel
  (cleared after ``rejected_clear`` s of sim time without one). Orders reach the graph at most one
  per ``order_interval`` wall seconds, the latest kept.
* :class:`AlertBoard`: the graph's alarms (``/diagnostics``) as ALR sentences, on every change and
  repeated while active.

Which mode steers (HTC's selected steering mode, IEC 61162-1): the gateway starts in track mode,
where an APB with the RMB of the same destination waypoint is a leg; an HTC with a heading to steer
in heading (S, H) or unstated mode is a heading order and puts the gateway in heading mode, where
APB/RMB are counted and not acted on; an HTC in track mode (T) goes back to track mode (the next
APB/RMB leg is sent even if it is the last one sent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Optional

from ship_base.alarms import Level
from ship_base.config import setting
from ship_base.geodesy import Datum
from ship_base.units import NS
from ship_nmea import encode
from ship_nmea.values import HeadingTrackControl, NorthReference, SteeringMode, TurnMode

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class GatewayConfig:
    """Rates of the output (sim time) and limits of the input (``config/nmea/<name>.yaml``).

    Attributes
    ----------
    heading_period : float
        HDT, THS and ROT [s] (YAML ``heading_period_s``): a gyro's 10 Hz.
    rudder_period : float
        RSA and the XDR of the other actuators (fins, pods) [s]: a rudder angle indicator's 5 Hz.
    attitude_period : float
        XDR roll and pitch [s]: a heel and trim sensor's 5 Hz.
    position_period : float
        ZDA, GGA, RMC, VTG [s]: a GNSS receiver's 1 Hz.
    water_speed_period : float
        VHW [s]: a speed log's 1 Hz.
    autopilot_period : float
        HTD [s]: the autopilot's 1 Hz.
    alarm_repeat : float
        ALR of every active alarm repeated every so many s of sim time (a change goes out at once).
    order_interval : float
        Wall s between two orders the gateway passes on to the graph; a later one replaces the one
        waiting (an HTC stream of changing headings steers by its latest).
    max_lines_per_second : int
        Valid lines per wall second from one peer acted on; more are counted as a flood (``FLOOD``).
    rejected_clear : float
        Sim s without a rejection of a cause before its alarm clears.
    track_input_timeout : float
        Wall s without APB, RMB or XTE, once a leg was sent, before ``track_input_lost`` is raised
        (the autopilot holds the leg).
    max_clients : int
        TCP clients served at once; more are refused at their connection.
    """

    heading_period: float = setting("heading_period_s", lo=0.0, hi=3600.0, lo_open=True, expect="a period in s", default=0.1)
    rudder_period: float = setting("rudder_period_s", lo=0.0, hi=3600.0, lo_open=True, expect="a period in s", default=0.2)
    attitude_period: float = setting("attitude_period_s", lo=0.0, hi=3600.0, lo_open=True, expect="a period in s", default=0.2)
    position_period: float = setting("position_period_s", lo=0.0, hi=3600.0, lo_open=True, expect="a period in s", default=1.0)
    water_speed_period: float = setting("water_speed_period_s", lo=0.0, hi=3600.0, lo_open=True, expect="a period in s", default=1.0)
    autopilot_period: float = setting("autopilot_period_s", lo=0.0, hi=3600.0, lo_open=True, expect="a period in s", default=1.0)
    alarm_repeat: float = setting("alarm_repeat_s", lo=0.0, hi=3600.0, lo_open=True, expect="a period in s", default=30.0)
    order_interval: float = setting("order_interval_s", lo=0.0, hi=60.0, expect="a time in wall s", default=1.0)
    max_lines_per_second: int = setting("max_lines_per_second", lo=1, hi=100_000, expect="a number of lines", default=100)
    rejected_clear: float = setting("rejected_clear_s", lo=0.0, hi=3600.0, expect="a time in s", default=10.0)
    track_input_timeout: float = setting("track_input_timeout_s", lo=0.0, hi=3600.0, lo_open=True, expect="a time in wall s",
                                         default=10.0)
    max_clients: int = setting("max_clients", lo=1, hi=64, expect="a number of TCP clients", default=8)

    @cached_property
    def periods_ns(self) -> dict[str, int]:
        """Each output group's period [ns]."""
        groups = ("heading", "rudder", "attitude", "position", "water_speed", "autopilot")
        return {g: int(round(getattr(self, f"{g}_period") * NS)) for g in groups}

    def check_periods(self, sample_period: float) -> None:
        """Every output period must be a whole number of the vessel's control periods (sentences go out on states).

        Raises
        ------
        ValueError
            Naming the period.
        """
        dt = int(round(sample_period * NS))
        for group, ns in self.periods_ns.items():
            if ns % dt:
                raise ValueError(f"{group}_period_s: {ns / NS:g} s is not a whole number of the vessel's {sample_period:g} s "
                                 "control periods (sentences go out on the plant's states)")


# ---- output -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Instruments:
    """What the bridge's instruments say at one state (SI; None: not available, sent as a null field).

    Attributes
    ----------
    heading : float
        Gyro heading [rad], clockwise from north.
    rate_of_turn : float or None
        [rad/s], positive to starboard.
    north, east : float
        Position on the plant's plane [m] (GGA and RMC convert it with the datum).
    sog : float or None
        Speed over ground [m/s].
    cog : float or None
        Course over ground [rad].
    stw : float or None
        Speed through the water [m/s] (the speed log's, longitudinal).
    steering : float or None
        The steering angle [rad], positive to starboard: the rudder, or the pods steering together.
    actuators : tuple of (str, float)
        Other actuators' angles [rad] for XDR (``FIN``, ``POD``), positive to starboard.
    roll, pitch : float or None
        [rad], roll positive starboard down, pitch positive bow up.
    """

    heading: float
    rate_of_turn: Optional[float]
    north: float
    east: float
    sog: Optional[float]
    cog: Optional[float]
    stw: Optional[float]
    steering: Optional[float]
    actuators: tuple[tuple[str, float], ...] = ()
    roll: Optional[float] = None
    pitch: Optional[float] = None


@dataclass(frozen=True)
class AutopilotReport:
    """What HTD reports of the autopilot (SI; None: not known).

    Attributes
    ----------
    track_mode : bool
        Steering a route (HTD steering mode T) rather than a heading (S).
    set_course : float or None
        The course it steers [rad] (heading to steer; in track mode also the track).
    command : float or None
        Its last steering command [rad], positive to starboard.
    steering_limit : float
        [rad].
    off_heading_limit : float or None
        [rad].
    turn_rate : float or None
        The rate of turn it turns at [rad/s] (turn mode T), None: not limited (turn mode N).
    off_track_limit : float or None
        Cross-track alarm limit [m] (track mode).
    off_heading, off_track : bool
        The autopilot's off-heading and cross-track alarms are active.
    """

    track_mode: bool
    set_course: Optional[float]
    command: Optional[float]
    steering_limit: float
    off_heading_limit: Optional[float]
    turn_rate: Optional[float]
    off_track_limit: Optional[float]
    off_heading: bool = False
    off_track: bool = False


def _htd(a: AutopilotReport, heading: float) -> str:
    control = HeadingTrackControl(
        override=False, rudder_angle=a.command, steering_mode=SteeringMode.TRACK if a.track_mode else SteeringMode.STAND_ALONE,
        turn_mode=TurnMode.RATE if a.turn_rate else TurnMode.NONE, rudder_limit=a.steering_limit,
        off_heading_limit=a.off_heading_limit, turn_rate=a.turn_rate, heading_to_steer=a.set_course,
        off_track_limit=a.off_track_limit if a.track_mode else None, track=a.set_course if a.track_mode else None,
        heading_reference=NorthReference.TRUE)
    rudder_ok = None if a.command is None else abs(a.command) < a.steering_limit
    return encode.htd(control, rudder_ok, not a.off_heading, (not a.off_track) if a.track_mode else None, heading)


def sentences_at(t_ns: int, inst: Instruments, config: GatewayConfig, datum: Datum,
                 autopilot: Optional[AutopilotReport] = None) -> list[str]:
    """The lines due at the state of sim time ``t_ns`` [ns], in the order they go out.

    A group is due when ``t_ns`` is a multiple of its period (:attr:`GatewayConfig.periods_ns`);
    HTD only with an ``autopilot`` report. Position sentences convert (north, east) with ``datum``
    (pymap3d, :class:`ship_base.geodesy.Datum`).
    """
    due = {g for g, period in config.periods_ns.items() if t_ns % period == 0}
    t = t_ns / NS
    out: list[str] = []
    if "position" in due:
        lat, lon = datum.to_geodetic(inst.north, inst.east)
        out += [encode.zda(t), encode.gga(t, lat, lon), encode.rmc(t, lat, lon, inst.sog, inst.cog), encode.vtg(inst.sog, inst.cog)]
    if "water_speed" in due:
        out.append(encode.vhw(inst.stw, inst.heading))
    if "autopilot" in due and autopilot is not None:
        out.append(_htd(autopilot, inst.heading))
    if "heading" in due:
        out += [encode.hdt(inst.heading), encode.ths(inst.heading), encode.rot(inst.rate_of_turn)]
    if "rudder" in due:
        out.append(encode.rsa(inst.steering))
        if inst.actuators:
            out.append(encode.xdr_angles(inst.actuators))
    if "attitude" in due:
        out.append(encode.xdr_angles(((encode.ROLL, inst.roll), (encode.PITCH, inst.pitch))))
    return out


# ---- alerts -------------------------------------------------------------------------------
@dataclass
class AlertBoard:
    """The graph's alarms as ALR sentences: one per change (raised, level changed, cleared), each active one repeated
    every ``repeat`` s of sim time after it last went out.

    Each alarm name (``<node>/<alarm>``) gets a number on its first appearance (1, 2, ...; the
    numbers of a run are in order of the alarms' first raising), and the ALR text is the name
    and the message, cut to fit the line. Acknowledgement is not modelled (always V).
    """

    repeat: float = 30.0
    numbers: dict[str, int] = field(default_factory=dict)
    active: dict[str, tuple[int, str, float, float]] = field(default_factory=dict)  # name -> (level, text, since, last sent) [s]

    def _line(self, name: str, active: bool, text: str, since: float) -> str:
        number = self.numbers.setdefault(name, min(len(self.numbers) + 1, 999))
        return encode.alr(since, number, active, False, f"{name}: {text}", talker="AG" if name.startswith("autopilot/") else "II")

    def update(self, t: float, alarms: list[tuple[str, int, str]]) -> list[str]:
        """Alarms published at sim time ``t`` [s] (``(name, level, message)``, level 0 = cleared): the ALR lines to send."""
        out = []
        for name, level, message in alarms:
            old = self.active.get(name)
            if level == Level.OK:
                if old is not None:
                    del self.active[name]
                    out.append(self._line(name, False, message, t))
            elif old is None or old[0] != level:
                self.active[name] = (level, message, t, t)
                out.append(self._line(name, True, message, t))
        return out

    def due(self, t: float) -> list[str]:
        """The active alarms whose last ALR is ``repeat`` s old at sim time ``t`` [s]."""
        out = []
        for name, (level, text, since, sent) in sorted(self.active.items()):
            if t - sent >= self.repeat:
                self.active[name] = (level, text, since, t)
                out.append(self._line(name, True, text, since))
        return out
