"""What a chart plotter sends the bridge, validated: HTC, APB, RMB and XTE lines to typed values or a rejection.

:func:`parse` takes one line (bytes or str, with or without its ``<CR><LF>``) and returns either
a frozen dataclass of the accepted sentence (:mod:`ship_nmea.received`: ``Htc``, ``Apb``, ``Rmb``,
``Xte``, in SI units) or a ``Rejection`` with its ``Cause``. It never raises on any input bytes;
the fields are read by :mod:`ship_nmea.fields`. The checks, in order; the first that fails is the cause:

1. ``OVERLONG``: more than 82 characters with ``<CR><LF>`` (80 without), checked before anything
   is read, so a 100 kB line costs nothing.
2. ``EMPTY``; 3. ``NON_ASCII``: a byte above 0x7F.
4. ``NO_START``: the first character is not ``$`` (``!`` encapsulation, garbage).
5. ``NO_CHECKSUM``: no ``*hh`` at the end (the checksum is mandatory in IEC 61162-1).
6. ``BAD_CHARACTER``: a control character (a CR or LF other than the final one included) or a
   reserved character (``$ * ! \\ ^ ~``) between ``$`` and ``*``.
7. ``BAD_CHECKSUM``: the XOR of the characters between ``$`` and ``*`` is not ``hh`` (hex digits
   in either case).
8. ``BAD_ADDRESS``: the address is not two upper-case letters (talker) and three (formatter).
9. ``UNSUPPORTED``: a formatter other than HTC, APB, RMB, XTE.
10. ``UNKNOWN_TALKER``: a talker not in the parser's list (:data:`DEFAULT_TALKERS`).
11. ``FIELD_COUNT``: not one of the sentence's field counts (older and newer editions: XTE 5 or 6,
    APB 14 or 15, RMB 13 or 14, HTC 13 or 14).
12. ``DATA_INVALID``: the sender marks its data not valid (a status or warning flag V, mode N);
    its other fields may then be empty, so this comes before the field checks.
13. Each field in order: ``MISSING_FIELD`` (a required field empty), ``MALFORMED_FIELD`` (not the
    field's syntax: ``nan``, ``inf``, ``1e308``, ``1.2.3``, an unknown letter), ``OUT_OF_RANGE``
    (a number outside the field's range, e.g. a bearing of 361 deg or a cross-track error of
    100 nm).

**Signs.** A cross-track error is positive to *starboard* of the track (the project's and
Fossen's, :func:`ship_sim.route.cross_track`): "steer left" (L) means the ship is to starboard,
so the error is +magnitude; "steer right" (R), -magnitude. Bearings and headings are [rad]
clockwise from north, with the north they are from (:class:`ship_nmea.values.NorthReference`): the
bridge has no magnetic variation, so a magnetic one is the caller's to refuse or convert.

:class:`RejectionCounter` counts results per cause and says when a cause is seen for the first
time, so that a gateway can raise one alarm per cause.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from ship_base.units import DEG, DEG_PER_MIN, KNOT, NMI
from ship_nmea.fields import MAX_XTE_NM, FieldRejected, Fields
from ship_nmea.received import Accepted, Apb, Cause, Htc, Rejection, Result, Rmb, Xte
from ship_nmea.sentence import MAX_LINE, RESERVED, checksum, is_address
from ship_nmea.values import (MAX_DISTANCE_NM, MAX_OFF_HEADING_DEG, MAX_RUDDER_DEG, MAX_TURN_RATE_DEG_MIN,
                              HeadingTrackControl, NorthReference, SteeringMode, TurnMode)

#: Talkers the parser listens to by default: ECS and ECDIS (OpenCPN's default talker is EC), GNSS
#: receivers with a route function, integrated instrumentation and navigation systems.
DEFAULT_TALKERS = frozenset({"EC", "EI", "GP", "GN", "II", "IN"})

_HEX = frozenset("0123456789ABCDEFabcdef")
_BAD_IN_BODY = frozenset(c for c in RESERVED if c != ",")


def _xte(talker: str, f: Fields) -> Xte:
    f.status(0)
    f.status(1)
    mode = f.mode(5)
    return Xte(talker, f.cross_track(2, MAX_XTE_NM), mode)


def _apb(talker: str, f: Fields) -> Apb:
    f.status(0)
    f.status(1)
    mode = f.mode(14)
    xte = f.cross_track(2, MAX_XTE_NM)
    return Apb(talker, xte, f.flag(5), f.flag(6), f.direction(7), f.enum(8, NorthReference), f.text(9),
               f.direction(10), f.enum(11, NorthReference), f.direction(12), f.enum(13, NorthReference), mode)


def _rmb(talker: str, f: Fields) -> Rmb:
    f.status(0)
    mode = f.mode(13)
    xte = f.cross_track_rmb(1)
    return Rmb(talker, xte, f.text(3), f.text(4), f.latitude(5), f.longitude(7),
               f.number(9, 0.0, 99999.9) * NMI, f.direction(10), f.number(11, -999.9, 999.9) * KNOT, f.flag(12), mode)


def _htc(talker: str, f: Fields) -> Htc:
    command = None
    if len(f.data) == 14:
        status = f.letter(13, "RC", required=False)
        command = None if status is None else status == "C"
    rudder = f.number(1, 0.0, MAX_RUDDER_DEG, required=False)
    side = f.letter(2, "LR", required=bool(rudder))
    control = HeadingTrackControl(
        override=f.flag(0, required=False),
        rudder_angle=None if rudder is None else (-rudder if side == "L" else rudder) * DEG,
        steering_mode=f.enum(3, SteeringMode, required=False),
        turn_mode=f.enum(4, TurnMode, required=False),
        rudder_limit=f.unsigned(5, MAX_RUDDER_DEG, DEG),
        off_heading_limit=f.unsigned(6, MAX_OFF_HEADING_DEG, DEG),
        turn_radius=f.unsigned(7, MAX_DISTANCE_NM, NMI),
        turn_rate=f.unsigned(8, MAX_TURN_RATE_DEG_MIN, DEG_PER_MIN),
        heading_to_steer=f.direction(9, required=False),
        off_track_limit=f.unsigned(10, MAX_DISTANCE_NM, NMI),
        track=f.direction(11, required=False),
        heading_reference=f.enum(12, NorthReference, required=False),
    )
    return Htc(talker, control, command)


#: Per formatter: the field counts of its editions and the reader of its fields.
SENTENCES: dict[str, tuple[frozenset[int], Callable[[str, Fields], Accepted]]] = {
    "XTE": (frozenset({5, 6}), _xte),
    "APB": (frozenset({14, 15}), _apb),
    "RMB": (frozenset({13, 14}), _rmb),
    "HTC": (frozenset({13, 14}), _htc),
}


def _excerpt(text: str | bytes) -> str:
    return repr(text[:40]) + ("..." if len(text) > 40 else "")


def parse(line: bytes | bytearray | str, talkers: frozenset[str] = DEFAULT_TALKERS) -> Result:
    """One line to its sentence (SI) or a :class:`Rejection` (see the module docstring).

    Parameters
    ----------
    line : bytes or str
        One line as received, its ``<CR><LF>`` (or ``<LF>``) optional.
    talkers : frozenset of str
        Talker identifiers accepted.

    Returns
    -------
    Xte, Apb, Rmb, Htc or Rejection
    """
    if len(line) > MAX_LINE:  # before reading the bytes, so a 100 kB line costs nothing
        return Rejection(Cause.OVERLONG, f"{len(line)} characters: {_excerpt(line)}")
    if not line.isascii():
        return Rejection(Cause.NON_ASCII, f"a non-ASCII character in {_excerpt(line)}")
    text = line if isinstance(line, str) else bytes(line).decode("ascii")
    text = text[:-2] if text.endswith("\r\n") else text[:-1] if text.endswith("\n") else text
    if len(text) > MAX_LINE - 2:
        return Rejection(Cause.OVERLONG, f"{len(text) + 2} characters with <CR><LF>: {_excerpt(text)}")
    if not text:
        return Rejection(Cause.EMPTY, "an empty line")
    if text[0] != "$":
        return Rejection(Cause.NO_START, f"starts with {text[0]!r}: {_excerpt(text)}")
    if len(text) < 4 or text[-3] != "*" or not set(text[-2:]) <= _HEX:
        return Rejection(Cause.NO_CHECKSUM, f"no *hh at the end of {_excerpt(text)}")
    body = text[1:-3]
    bad = next((c for c in body if c in _BAD_IN_BODY or not " " <= c <= "~"), None)
    if bad is not None:
        return Rejection(Cause.BAD_CHARACTER, f"{bad!r} inside {_excerpt(text)}")
    if checksum(body) != int(text[-2:], 16):
        return Rejection(Cause.BAD_CHECKSUM, f"*{text[-2:]} given, *{checksum(body):02X} computed: {_excerpt(text)}")
    address, _, rest = body.partition(",")
    if not is_address(address):
        return Rejection(Cause.BAD_ADDRESS, f"address {address[:10]!r}")
    talker, formatter = address[:2], address[2:]
    if formatter not in SENTENCES:
        return Rejection(Cause.UNSUPPORTED, f"{formatter} from {talker}")
    if talker not in talkers:
        return Rejection(Cause.UNKNOWN_TALKER, f"{formatter} from talker {talker!r}, not one of {', '.join(sorted(talkers))}")
    counts, reader = SENTENCES[formatter]
    data = rest.split(",") if "," in body else []
    if len(data) not in counts:
        return Rejection(Cause.FIELD_COUNT, f"{formatter} with {len(data)} fields, expected {' or '.join(map(str, sorted(counts)))}")
    try:
        return reader(talker, Fields(formatter, data))
    except FieldRejected as rejected:
        return Rejection(rejected.cause, rejected.detail)


@dataclass
class RejectionCounter:
    """Counts of accepted lines and of rejections per cause.

    :meth:`record` says whether a rejection is the first of its cause, the moment a gateway
    raises its alarm for that cause (once per cause, not per line).
    """

    accepted: int = 0
    rejected: dict[Cause, int] = field(default_factory=dict)

    def record(self, result: Result) -> bool:
        """Count ``result``; True if it is a rejection whose cause had not been seen before."""
        if not isinstance(result, Rejection):
            self.accepted += 1
            return False
        seen = self.rejected.get(result.cause, 0)
        self.rejected[result.cause] = seen + 1
        return seen == 0

    @property
    def total_rejected(self) -> int:
        return sum(self.rejected.values())
