"""What the parser of :mod:`ship_nmea.parse` returns: an accepted sentence in SI, or a rejection and its cause.

The accepted sentences are frozen dataclasses (:class:`Htc`, :class:`Apb`, :class:`Rmb`,
:class:`Xte`); a refused line is a :class:`Rejection` with its :class:`Cause` (the order in which
the causes are checked: :mod:`ship_nmea.parse`). Signs and north references as there: a cross-track
error is positive to starboard of the track, bearings and headings [rad] clockwise from north.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Union

from ship_nmea.values import HeadingTrackControl, NorthReference


class Cause(Enum):
    """Why a line was rejected (the order of the checks: :mod:`ship_nmea.parse`)."""

    OVERLONG = "longer than 82 characters"
    EMPTY = "an empty line"
    NON_ASCII = "a byte outside 7-bit ASCII"
    NO_START = "does not start with $"
    NO_CHECKSUM = "no *hh checksum at its end"
    BAD_CHARACTER = "a control or reserved character inside the sentence"
    BAD_CHECKSUM = "the checksum does not match"
    BAD_ADDRESS = "the address is not a 2-letter talker and a 3-letter formatter"
    UNSUPPORTED = "a sentence the bridge does not take"
    UNKNOWN_TALKER = "a talker the bridge does not listen to"
    FIELD_COUNT = "a wrong number of fields"
    DATA_INVALID = "the sender marks its data not valid"
    MISSING_FIELD = "a required field is empty"
    MALFORMED_FIELD = "a field is not in its format"
    OUT_OF_RANGE = "a value outside its field's range"


@dataclass(frozen=True)
class Rejection:
    """A line refused: its cause and a short, printable account of it."""

    cause: Cause
    detail: str


@dataclass(frozen=True)
class Xte:
    """XTE, cross-track error, measured.

    Attributes
    ----------
    talker : str
    cross_track_error : float
        [m], positive to starboard of the track.
    mode : str or None
        Mode indicator (A, D, E, F, M, P, R, S), None in the 5-field form.
    """

    talker: str
    cross_track_error: float
    mode: str | None


@dataclass(frozen=True)
class Apb:
    """APB, heading/track controller (autopilot) sentence B.

    Attributes
    ----------
    talker : str
    cross_track_error : float
        [m], positive to starboard of the track.
    arrival_circle_entered, perpendicular_passed : bool
        At the destination waypoint.
    bearing_origin_to_destination : float
        [rad], from the north in ``bearing_origin_reference``.
    bearing_origin_reference : NorthReference
    destination_id : str
    bearing_to_destination : float
        From the present position [rad].
    bearing_to_destination_reference : NorthReference
    heading_to_steer : float
        To the destination [rad].
    heading_to_steer_reference : NorthReference
    mode : str or None
    """

    talker: str
    cross_track_error: float
    arrival_circle_entered: bool
    perpendicular_passed: bool
    bearing_origin_to_destination: float
    bearing_origin_reference: NorthReference
    destination_id: str
    bearing_to_destination: float
    bearing_to_destination_reference: NorthReference
    heading_to_steer: float
    heading_to_steer_reference: NorthReference
    mode: str | None


@dataclass(frozen=True)
class Rmb:
    """RMB, recommended minimum navigation information.

    Attributes
    ----------
    talker : str
    cross_track_error : float
        [m], positive to starboard of the track.
    origin_id, destination_id : str
        Waypoint identifiers (origin may be empty).
    destination_lat_deg, destination_lon_deg : float
        Geodetic position of the destination waypoint [deg], north and east positive.
    range_to_destination : float
        [m].
    bearing_to_destination : float
        [rad], true.
    closing_velocity : float
        Velocity towards the destination [m/s] (negative when moving away).
    arrived : bool
        Arrival alarm (A: arrival circle entered or perpendicular passed).
    mode : str or None
    """

    talker: str
    cross_track_error: float
    origin_id: str
    destination_id: str
    destination_lat_deg: float
    destination_lon_deg: float
    range_to_destination: float
    bearing_to_destination: float
    closing_velocity: float
    arrived: bool
    mode: str | None


@dataclass(frozen=True)
class Htc:
    """HTC, heading/track control command: a heading order (or track, or rudder order).

    Attributes
    ----------
    talker : str
    control : HeadingTrackControl
        Fields 1-13 in SI; a null field is None (no value).
    command : bool or None
        Field 14 of the newer edition, the sentence status flag: True for C (a command to change
        settings), False for R (a report of the current settings); None in the 13-field form
        (every HTC is a command).
    """

    talker: str
    control: HeadingTrackControl
    command: bool | None


Accepted = Union[Xte, Apb, Rmb, Htc]
Result = Union[Xte, Apb, Rmb, Htc, Rejection]
