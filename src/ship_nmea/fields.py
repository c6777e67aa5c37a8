"""Readers of the data fields of one NMEA sentence: each returns the field in SI or raises :class:`FieldRejected`.

A reader names the field (formatter and position) and the cause (:class:`~ship_nmea.received.Cause`):
``MISSING_FIELD``, ``MALFORMED_FIELD``, ``OUT_OF_RANGE`` or, for a status or mode flag that marks
the data not valid, ``DATA_INVALID``. :func:`ship_nmea.parse.parse` turns the first of them into a
:class:`~ship_nmea.received.Rejection`.
"""

from __future__ import annotations

import math
import re
from enum import Enum

from ship_base.units import DEG, NMI
from ship_nmea.received import Cause

_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)")
_LAT = re.compile(r"([0-9]{2})([0-9]{2}(?:\.[0-9]*)?)")
_LON = re.compile(r"([0-9]{3})([0-9]{2}(?:\.[0-9]*)?)")
#: Largest cross-track error accepted [n.mile], in XTE, APB and RMB alike. The standard asks a sender to cap RMB's
#: field at 9.99, but OpenCPN writes the error as it is (``%.3f``): a cap here would refuse a plotter's real RMB.
MAX_XTE_NM = 99.99


class FieldRejected(Exception):
    """Raised inside the field readers, turned into a :class:`~ship_nmea.received.Rejection` by the parser."""

    def __init__(self, cause: Cause, detail: str) -> None:
        super().__init__(detail)
        self.cause = cause
        self.detail = detail


class Fields:
    """Readers of the data fields of one sentence, each raising :class:`FieldRejected` naming the field."""

    def __init__(self, formatter: str, data: list[str]) -> None:
        self.formatter = formatter
        self.data = data

    def _where(self, i: int) -> str:
        return f"{self.formatter} field {i + 1} {self.data[i]!r}"

    def text(self, i: int) -> str:
        return self.data[i]

    def number(self, i: int, lo: float, hi: float, required: bool = True) -> float | None:
        text = self.data[i]
        if not text:
            if required:
                raise FieldRejected(Cause.MISSING_FIELD, f"{self.formatter} field {i + 1} is empty")
            return None
        if not _NUMBER.fullmatch(text):
            raise FieldRejected(Cause.MALFORMED_FIELD, f"{self._where(i)} is not a decimal number")
        value = float(text)
        if not (math.isfinite(value) and lo <= value <= hi):
            raise FieldRejected(Cause.OUT_OF_RANGE, f"{self._where(i)} is outside {lo:g}..{hi:g}")
        return value

    def letter(self, i: int, allowed: str, required: bool = True) -> str | None:
        text = self.data[i]
        if not text:
            if required:
                raise FieldRejected(Cause.MISSING_FIELD, f"{self.formatter} field {i + 1} is empty")
            return None
        if len(text) != 1 or text not in allowed:
            raise FieldRejected(Cause.MALFORMED_FIELD, f"{self._where(i)} is not one of {', '.join(allowed)}")
        return text

    def status(self, i: int) -> None:
        """A data-valid flag: A passes, V rejects the sentence as DATA_INVALID."""
        if self.letter(i, "AV") == "V":
            raise FieldRejected(Cause.DATA_INVALID, f"{self.formatter} field {i + 1} is V (data not valid)")

    def mode(self, i: int) -> str | None:
        """The optional mode indicator (last field of the newer editions); N rejects as DATA_INVALID."""
        if i >= len(self.data):
            return None
        mode = self.letter(i, "ADEFMNPRS", required=False)
        if mode == "N":
            raise FieldRejected(Cause.DATA_INVALID, f"{self.formatter} field {i + 1} is N (data not valid)")
        return mode

    def flag(self, i: int, required: bool = True) -> bool | None:
        value = self.letter(i, "AV", required)
        return None if value is None else value == "A"

    def enum(self, i: int, kind: type[Enum], required: bool = True):
        value = self.letter(i, "".join(m.value for m in kind), required)
        return None if value is None else kind(value)

    def direction(self, i: int, required: bool = True) -> float | None:
        """A direction in degrees 0..360 as [rad]."""
        value = self.number(i, 0.0, 360.0, required)
        return None if value is None else value * DEG

    def cross_track(self, i: int, limit_nm: float) -> float:
        """Fields i (magnitude), i + 1 (direction to steer L/R), i + 2 (unit N or K) as a signed error [m]."""
        magnitude = self.number(i, 0.0, limit_nm)
        steer = self.letter(i + 1, "LR", required=magnitude != 0.0)
        unit = self.letter(i + 2, "NK")
        metres = magnitude * (NMI if unit == "N" else 1000.0)
        if unit == "K" and metres > limit_nm * NMI:
            raise FieldRejected(Cause.OUT_OF_RANGE, f"{self._where(i)} km is beyond {limit_nm:g} n.miles")
        return metres if steer == "L" else -metres

    def cross_track_rmb(self, i: int) -> float:
        """RMB's fields i (magnitude, n.miles) and i + 1 (direction to steer): no unit field."""
        magnitude = self.number(i, 0.0, MAX_XTE_NM)
        steer = self.letter(i + 1, "LR", required=magnitude != 0.0)
        return magnitude * NMI if steer == "L" else -magnitude * NMI

    def unsigned(self, i: int, hi: float, scale: float) -> float | None:
        """An optional field 0..hi, times ``scale`` (to SI)."""
        value = self.number(i, 0.0, hi, required=False)
        return None if value is None else value * scale

    def latitude(self, i: int) -> float:
        """Fields i (``ddmm.mm``) and i + 1 (N or S) as signed degrees, north positive."""
        return self.coordinate(i, _LAT, 90.0, "NS")

    def longitude(self, i: int) -> float:
        """Fields i (``dddmm.mm``) and i + 1 (E or W) as signed degrees, east positive."""
        return self.coordinate(i, _LON, 180.0, "EW")

    def coordinate(self, i: int, pattern: re.Pattern, limit: float, hemispheres: str) -> float:
        """Fields i (``ddmm.mm`` / ``dddmm.mm``) and i + 1 (hemisphere) as signed degrees."""
        text = self.data[i]
        if not text:
            raise FieldRejected(Cause.MISSING_FIELD, f"{self.formatter} field {i + 1} is empty")
        match = pattern.fullmatch(text)
        if not match:
            raise FieldRejected(Cause.MALFORMED_FIELD, f"{self._where(i)} is not a {'ddmm.mm' if limit == 90 else 'dddmm.mm'} position")
        degrees, minutes = int(match.group(1)), float(match.group(2))
        value = degrees + minutes / 60.0
        if minutes >= 60.0 or value > limit:
            raise FieldRejected(Cause.OUT_OF_RANGE, f"{self._where(i)} is beyond {limit:g} deg or has 60 minutes or more")
        hemisphere = self.letter(i + 1, hemispheres)
        return value if hemisphere == hemispheres[0] else -value
