"""The chart plotter's input: HTC, APB, RMB and XTE lines round-trip to SI values; every hostile line is rejected
with its cause, counted, and nothing raises (10,000 seeded lines)."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pynmea2
import pytest

import nmea_reference  # noqa: F401  (registers HTC with pynmea2, whose lines the tests build)
from ship_base.units import DEG, DEG_PER_MIN, KNOT, NMI
from ship_nmea.parse import DEFAULT_TALKERS, RejectionCounter, parse
from ship_nmea.received import Apb, Cause, Htc, Rejection, Rmb, Xte
from ship_nmea.values import NorthReference, SteeringMode, TurnMode

SEED = 61162


def render(talker: str, formatter: str, fields: list[str], newline: bool = True) -> str:
    """A line built by pynmea2 (its own checksum), not by the code under test."""
    return pynmea2.TalkerSentence(talker, formatter, list(fields)).render() + ("\r\n" if newline else "")


def with_checksum(body: str) -> str:
    """``$body*hh`` for any body, even one pynmea2 would not build."""
    x = 0
    for c in body:
        x ^= ord(c)
    return f"${body}*{x:02X}\r\n"


# ---- field lists of valid sentences, from values (the tests' own formatting) ----------------------
def xte_fields(e_nm: float, mode: str | None = "A") -> list[str]:
    f = ["A", "A", f"{abs(e_nm):.3f}", "L" if e_nm >= 0 else "R", "N"]
    return f + ([mode] if mode is not None else [])


def apb_fields(e_nm, arrived, passed, b_origin, dest, b_dest, hts, ref="T", mode="A") -> list[str]:
    f = ["A", "A", f"{abs(e_nm):.3f}", "L" if e_nm >= 0 else "R", "N", "A" if arrived else "V", "A" if passed else "V",
         f"{b_origin:.1f}", ref, dest, f"{b_dest:.1f}", ref, f"{hts:.1f}", ref]
    return f + ([mode] if mode is not None else [])


def _dm(value: float, digits: int) -> str:
    d = int(abs(value))
    return f"{d:0{digits}d}{(abs(value) - d) * 60:08.5f}"


def rmb_fields(e_nm, origin, dest, lat, lon, range_nm, bearing, vmg_kn, arrived, mode="A") -> list[str]:
    f = ["A", f"{abs(e_nm):.2f}", "L" if e_nm >= 0 else "R", origin, dest, _dm(lat, 2), "N" if lat >= 0 else "S",
         _dm(lon, 3), "E" if lon >= 0 else "W", f"{range_nm:.3f}", f"{bearing:.1f}", f"{vmg_kn:.1f}", "A" if arrived else "V"]
    return f + ([mode] if mode is not None else [])


def htc_fields(rudder_deg=None, mode="S", hts=None, track=None, status=None) -> list[str]:
    rudder = "" if rudder_deg is None else f"{abs(rudder_deg):.1f}"
    side = "" if rudder_deg is None else ("R" if rudder_deg >= 0 else "L")
    f = ["V", rudder, side, mode, "T", "30.0", "10.0", "0.500", "20.0", "" if hts is None else f"{hts:.1f}", "0.050",
         "" if track is None else f"{track:.1f}", "T"]
    return f + ([status] if status is not None else [])


# ---- round trips ---------------------------------------------------------------------------------
def test_xte_round_trip():
    rng = np.random.default_rng(SEED)
    for e_nm in rng.uniform(-9.99, 9.99, 300):
        for mode in ("A", None):
            msg = parse(render("EC", "XTE", xte_fields(e_nm, mode)))
            assert isinstance(msg, Xte) and msg.talker == "EC" and msg.mode == mode
            assert msg.cross_track_error == pytest.approx(round(e_nm, 3) * NMI, abs=1e-9)


def test_cross_track_sign_is_positive_to_starboard_of_the_track():
    """Steer left (L): the ship is to starboard of the track, e > 0 (Fossen's and ship_sim.route's sign)."""
    assert parse(render("EC", "XTE", ["A", "A", "0.10", "L", "N"])).cross_track_error == pytest.approx(0.1 * NMI)
    assert parse(render("EC", "XTE", ["A", "A", "0.10", "R", "N"])).cross_track_error == pytest.approx(-0.1 * NMI)
    assert parse(render("EC", "XTE", ["A", "A", "0.0", "", "N"])).cross_track_error == 0.0  # on the track: no direction
    assert parse(render("EC", "XTE", ["A", "A", "1.5", "R", "K"])).cross_track_error == pytest.approx(-1500.0)


def test_apb_round_trip():
    rng = np.random.default_rng(SEED + 1)
    for _ in range(300):
        e_nm = rng.uniform(-9.99, 9.99)
        arrived, passed = bool(rng.integers(2)), bool(rng.integers(2))
        b_origin, b_dest, hts = rng.uniform(0, 360, 3)
        ref = "TM"[rng.integers(2)]
        dest = f"WP{rng.integers(1000):03d}"
        msg = parse(render("EC", "APB", apb_fields(e_nm, arrived, passed, b_origin, dest, b_dest, hts, ref)))
        assert isinstance(msg, Apb)
        assert msg.cross_track_error == pytest.approx(round(e_nm, 3) * NMI, abs=1e-9)
        assert (msg.arrival_circle_entered, msg.perpendicular_passed, msg.destination_id) == (arrived, passed, dest)
        assert msg.bearing_origin_to_destination == pytest.approx(round(b_origin, 1) * DEG, abs=1e-12)
        assert msg.bearing_to_destination == pytest.approx(round(b_dest, 1) * DEG, abs=1e-12)
        assert msg.heading_to_steer == pytest.approx(round(hts, 1) * DEG, abs=1e-12)
        assert msg.heading_to_steer_reference is NorthReference(ref) is msg.bearing_origin_reference
    assert parse(render("EC", "APB", apb_fields(0.1, False, False, 10, "001", 11, 12, mode=None))).mode is None


def test_rmb_round_trip():
    rng = np.random.default_rng(SEED + 2)
    for _ in range(300):
        e_nm, lat, lon = rng.uniform(-9.99, 9.99), rng.uniform(-89.9, 89.9), rng.uniform(-179.9, 179.9)
        range_nm, bearing, vmg = rng.uniform(0, 500), rng.uniform(0, 360), rng.uniform(-20, 20)
        arrived = bool(rng.integers(2))
        msg = parse(render("GP", "RMB", rmb_fields(e_nm, "001", "002", lat, lon, range_nm, bearing, vmg, arrived)))
        assert isinstance(msg, Rmb), msg
        assert msg.cross_track_error == pytest.approx(round(e_nm, 2) * NMI, abs=1e-9)
        assert (msg.origin_id, msg.destination_id, msg.arrived) == ("001", "002", arrived)
        assert msg.destination_lat_deg == pytest.approx(lat, abs=0.5e-5 / 60 + 1e-12)
        assert msg.destination_lon_deg == pytest.approx(lon, abs=0.5e-5 / 60 + 1e-12)
        assert msg.range_to_destination == pytest.approx(round(range_nm, 3) * NMI, abs=1e-6)
        assert msg.bearing_to_destination == pytest.approx(round(bearing, 1) * DEG, abs=1e-12)
        assert msg.closing_velocity == pytest.approx(round(vmg, 1) * KNOT, abs=1e-9)


def test_htc_round_trip():
    rng = np.random.default_rng(SEED + 3)
    for _ in range(300):
        rudder, hts, track = rng.uniform(-35, 35), rng.uniform(0, 360), rng.uniform(0, 360)
        mode = "MSHTR"[rng.integers(5)]
        status = [None, "C", "R"][rng.integers(3)]
        msg = parse(render("IN", "HTC", htc_fields(rudder, mode, hts, track, status)))
        assert isinstance(msg, Htc), msg
        c = msg.control
        assert c.override is False and c.steering_mode is SteeringMode(mode) and c.turn_mode is TurnMode.RATE
        assert c.rudder_angle == pytest.approx(round(rudder, 1) * DEG, abs=1e-12)
        assert (c.rudder_limit, c.off_heading_limit) == pytest.approx((30 * DEG, 10 * DEG))
        assert (c.turn_radius, c.turn_rate, c.off_track_limit) == pytest.approx((0.5 * NMI, 20 * DEG_PER_MIN, 0.05 * NMI))
        assert c.heading_to_steer == pytest.approx(round(hts, 1) * DEG, abs=1e-12)
        assert c.track == pytest.approx(round(track, 1) * DEG, abs=1e-12)
        assert c.heading_reference is NorthReference.TRUE
        assert msg.command == {None: None, "C": True, "R": False}[status]


def test_htc_rudder_to_port_is_negative_and_null_fields_are_none():
    assert parse(render("IN", "HTC", htc_fields(rudder_deg=-12.5))).control.rudder_angle == pytest.approx(-12.5 * DEG)
    empty = parse(render("IN", "HTC", [""] * 13))
    assert isinstance(empty, Htc) and all(v is None for v in vars(empty.control).values())


def test_the_bridges_own_htd_fields_read_back_as_an_htc():
    """HTC and HTD share fields 1-13: what the encoder writes the parser reads (the 13 fields relabelled)."""
    from ship_nmea.encode import htd
    from ship_nmea.values import HeadingTrackControl
    control = HeadingTrackControl(False, -0.1, SteeringMode.TRACK, TurnMode.RADIUS, 0.5, 0.2, 900.0, 0.004, 1.2, 90.0,
                                  1.25, NorthReference.TRUE)
    fields = htd(control).split("*")[0].split(",")[1:14]
    back = parse(render("II", "HTC", fields)).control
    half_step = {"rudder_angle": 0.05 * DEG, "rudder_limit": 0.05 * DEG, "off_heading_limit": 0.05 * DEG,
                 "heading_to_steer": 0.05 * DEG, "track": 0.05 * DEG, "turn_radius": 0.0005 * NMI,
                 "off_track_limit": 0.0005 * NMI, "turn_rate": 0.05 * DEG_PER_MIN}
    for name, value in vars(control).items():
        got = getattr(back, name)
        assert got == (pytest.approx(value, abs=half_step[name] + 1e-12) if name in half_step else value), name


def test_opencpns_autopilot_output_is_accepted():
    """Lines as OpenCPN's autopilot output writes them: every number "%.3f", a direction to steer even on the track,
    RMB with its mode indicator and an XTE beyond RMB's nominal 9.99 nm cap, APB in the 14-field form; RMC beside
    them is not taken."""
    rmb = parse(render("EC", "RMB", ["A", "12.345", "R", "001", "002", "5233.2352", "N", "00354.0000", "E", "2.345",
                                     "44.981", "-3.602", "V", "A"]))
    assert isinstance(rmb, Rmb) and rmb.cross_track_error == pytest.approx(-12.345 * NMI)
    assert rmb.closing_velocity == pytest.approx(-3.602 * KNOT) and rmb.destination_lat_deg == pytest.approx(52 + 33.2352 / 60)
    apb = parse(render("EC", "APB", ["A", "A", "0.000", "L", "N", "V", "V", "44.981", "T", "002", "360.000", "T",
                                     "-0.000", "T"]))
    assert isinstance(apb, Apb) and apb.cross_track_error == 0.0 and apb.mode is None
    assert apb.heading_to_steer == 0.0 and apb.bearing_to_destination == pytest.approx(2 * 3.141592653589793)
    assert isinstance(parse(render("EC", "XTE", ["A", "A", "0.012", "R", "N"])), Xte)
    rmc = parse(render("EC", "RMC", ["081234", "A", "5230.0000", "N", "00354.0000", "E", "7.000", "30.000", "210625",
                                     "361.000", "", "A"]))
    assert rmc.cause is Cause.UNSUPPORTED
    no_fix = parse(render("EC", "APB", ["V", "V", "0.000", "R", "N", "V", "V", "44.981", "T", "002", "45.000", "T",
                                        "45.000", "T"]))
    assert no_fix.cause is Cause.DATA_INVALID


def test_a_line_may_come_without_its_line_end_or_with_lower_case_hex():
    line = render("EC", "XTE", xte_fields(0.5), newline=False)
    assert isinstance(parse(line), Xte) and isinstance(parse(line + "\n"), Xte)
    assert isinstance(parse(line[:-2] + line[-2:].lower()), Xte)
    assert isinstance(parse(line.encode("ascii")), Xte) and isinstance(parse(bytearray(line.encode())), Xte)


# ---- rejections, one by one ------------------------------------------------------------------------
GOOD = render("EC", "XTE", xte_fields(0.25))


@pytest.mark.parametrize("line, cause", [
    ("$" + "A" * 100 + "\r\n", Cause.OVERLONG),
    ("$ECXTE," + "0" * 74, Cause.OVERLONG),  # 81 characters without a line end: 83 with it
    ("", Cause.EMPTY), ("\r\n", Cause.EMPTY),
    ("$ECXTE,A,A,0.25,L,N,\u00e9*00", Cause.NON_ASCII), (b"$EC\xff", Cause.NON_ASCII),
    ("!AIVDM,1,1,,A,13aEOK?P00PD2wVMdLDRhgvL289?,0*26", Cause.NO_START), (GOOD[1:], Cause.NO_START),
    (GOOD.split("*")[0], Cause.NO_CHECKSUM), (GOOD.split("*")[0] + "*G1", Cause.NO_CHECKSUM), ("$", Cause.NO_CHECKSUM),
    (with_checksum("ECXTE,A,A,0.25,L,N\x00"), Cause.BAD_CHARACTER), (with_checksum("ECXTE,A,A\r,0.25,L,N"), Cause.BAD_CHARACTER),
    (with_checksum("ECXTE,A,A,0.25,L,N!"), Cause.BAD_CHARACTER), (with_checksum("ECXTE,A,A,0.25$,L,N"), Cause.BAD_CHARACTER),
    (GOOD.replace("*", "*F").replace("\r\n", "")[:-1] + "\r\n", Cause.BAD_CHECKSUM),
    (with_checksum("ECxTE,A,A,0.25,L,N"), Cause.BAD_ADDRESS), (with_checksum("EC1TE,A"), Cause.BAD_ADDRESS),
    (with_checksum("ECXT"), Cause.BAD_ADDRESS), (with_checksum(""), Cause.BAD_ADDRESS),
    (render("GP", "GGA", ["123519", "4807.038", "N", "01131.000", "E", "1", "08", "0.9", "545.4", "M", "46.9", "M", "", ""]),
     Cause.UNSUPPORTED),
    (with_checksum("PGRME,15.0,M,45.0,M,25.0,M"), Cause.UNSUPPORTED),
    (render("XX", "XTE", xte_fields(0.25)), Cause.UNKNOWN_TALKER), (render("HE", "HTC", [""] * 13), Cause.UNKNOWN_TALKER),
    (render("EC", "XTE", xte_fields(0.25)[:4]), Cause.FIELD_COUNT), (render("EC", "APB", ["A"] * 16), Cause.FIELD_COUNT),
    (with_checksum("ECXTE"), Cause.FIELD_COUNT),
    (render("EC", "XTE", ["V", "A", "", "", "N"]), Cause.DATA_INVALID),
    (render("EC", "XTE", ["A", "V", "0.1", "L", "N"]), Cause.DATA_INVALID),
    (render("EC", "XTE", xte_fields(0.25, "N")), Cause.DATA_INVALID),
    (render("GP", "RMB", ["V"] + [""] * 12), Cause.DATA_INVALID),
    (render("EC", "XTE", ["A", "A", "", "L", "N"]), Cause.MISSING_FIELD),
    (render("EC", "XTE", ["A", "A", "0.3", "", "N"]), Cause.MISSING_FIELD),
    (render("EC", "APB", apb_fields(0.1, False, False, 10, "001", 11, 12)[:12] + ["", "T"]), Cause.MISSING_FIELD),
    (render("EC", "XTE", ["A", "A", "nan", "L", "N"]), Cause.MALFORMED_FIELD),
    (render("EC", "XTE", ["A", "A", "inf", "L", "N"]), Cause.MALFORMED_FIELD),
    (render("EC", "XTE", ["A", "A", "1e308", "L", "N"]), Cause.MALFORMED_FIELD),
    (render("EC", "XTE", ["A", "A", "1.2.3", "L", "N"]), Cause.MALFORMED_FIELD),
    (render("EC", "XTE", ["A", "A", "0.1", "X", "N"]), Cause.MALFORMED_FIELD),
    (render("EC", "XTE", ["A", "A", "0.1", "L", "M"]), Cause.MALFORMED_FIELD),
    (render("EC", "XTE", ["B", "A", "0.1", "L", "N"]), Cause.MALFORMED_FIELD),
    (render("GP", "RMB", rmb_fields(0.1, "1", "2", 52.5, 3.9, 1, 2, 3, False)[:5] + ["52x0.0", "N"]
            + rmb_fields(0.1, "1", "2", 52.5, 3.9, 1, 2, 3, False)[7:]), Cause.MALFORMED_FIELD),
    (render("EC", "XTE", ["A", "A", "-0.1", "L", "N"]), Cause.OUT_OF_RANGE),
    (render("EC", "XTE", ["A", "A", "100.0", "L", "N"]), Cause.OUT_OF_RANGE),
    (render("EC", "XTE", ["A", "A", "1" + "0" * 60, "L", "N"]), Cause.OUT_OF_RANGE),
    (render("GP", "RMB", rmb_fields(100.5, "1", "2", 52.5, 3.9, 1, 2, 3, False)), Cause.OUT_OF_RANGE),
    (render("GP", "RMB", rmb_fields(0.1, "1", "2", 52.5, 3.9, 1, 360.5, 3, False)), Cause.OUT_OF_RANGE),
    (render("GP", "RMB", rmb_fields(0.1, "1", "2", 52.5, 3.9, 1, 2, 3, False)[:5] + ["9100.000", "N"]
            + rmb_fields(0.1, "1", "2", 52.5, 3.9, 1, 2, 3, False)[7:]), Cause.OUT_OF_RANGE),
    (render("GP", "RMB", rmb_fields(0.1, "1", "2", 52.5, 3.9, 1, 2, 3, False)[:5] + ["5260.000", "N"]
            + rmb_fields(0.1, "1", "2", 52.5, 3.9, 1, 2, 3, False)[7:]), Cause.OUT_OF_RANGE),
    (render("IN", "HTC", htc_fields(hts=400.0)), Cause.OUT_OF_RANGE),
    (render("IN", "HTC", htc_fields(rudder_deg=95.0)), Cause.OUT_OF_RANGE),
])
def test_each_cause(line, cause):
    result = parse(line)
    assert isinstance(result, Rejection), result
    assert result.cause is cause, result.detail
    assert result.detail and result.detail.isprintable()


def test_the_talker_list_is_the_callers():
    line = render("XX", "XTE", xte_fields(0.25))
    assert isinstance(parse(line, talkers=frozenset({"XX"})), Xte)
    assert parse(render("EC", "XTE", xte_fields(0.25)), talkers=frozenset({"XX"})).cause is Cause.UNKNOWN_TALKER
    assert "EC" in DEFAULT_TALKERS  # OpenCPN's default talker


def test_the_counter_says_when_a_cause_is_new():
    counter = RejectionCounter()
    assert counter.record(parse(GOOD)) is False
    assert counter.record(parse("garbage")) is True  # NO_START, first
    assert counter.record(parse("garbage again")) is False
    assert counter.record(parse("")) is True  # EMPTY, first
    assert counter.record(parse(GOOD)) is False
    assert (counter.accepted, counter.rejected, counter.total_rejected) == (2, {Cause.NO_START: 2, Cause.EMPTY: 1}, 3)


# ---- fuzz --------------------------------------------------------------------------------------------
def _valid_line(rng) -> str:
    kind = rng.integers(4)
    if kind == 0:
        return render("EC", "XTE", xte_fields(rng.uniform(-9, 9)))
    if kind == 1:
        return render("EC", "APB", apb_fields(rng.uniform(-9, 9), False, False, *rng.uniform(0, 360, 1), "001",
                                              *rng.uniform(0, 360, 2)))
    if kind == 2:
        return render("GP", "RMB", rmb_fields(rng.uniform(-9, 9), "A", "B", rng.uniform(-80, 80), rng.uniform(-170, 170),
                                              rng.uniform(0, 99), rng.uniform(0, 359), rng.uniform(-9, 9), False))
    return render("IN", "HTC", htc_fields(rng.uniform(-30, 30), "S", rng.uniform(0, 359)))


def _fields_of(line: str) -> tuple[str, list[str]]:
    body = line[1:line.index("*")]
    address, *fields = body.split(",")
    return address, fields


COUNTS = {"XTE": {5, 6}, "APB": {14, 15}, "RMB": {13, 14}, "HTC": {13, 14}}  # the editions' field counts
NUMERIC = {"XTE": [2], "APB": [2, 7, 10, 12], "RMB": [1, 9, 10, 11], "HTC": [5, 6, 7, 8, 9]}
REQUIRED = {"XTE": [2, 4], "APB": [2, 4, 5, 6, 7, 8, 10, 11, 12, 13], "RMB": [1, 5, 6, 7, 8, 9, 10, 11, 12], "HTC": []}


_PRINTABLE = np.random.default_rng(SEED).integers(32, 127, 200_000, dtype=np.uint8).tobytes().decode()


def _hostile(rng, kind: str) -> tuple[str | bytes, Cause | None]:
    """A line of the given kind and the cause it must be rejected with (None: accepted; "any": unpredictable)."""
    good = _valid_line(rng)
    address, fields = _fields_of(good)
    formatter = address[2:]
    if kind == "valid":
        return good, None
    if kind == "bad_checksum":
        given = int(good[-4:-2], 16)
        return good[:-4] + f"{(given ^ int(rng.integers(1, 256))):02X}\r\n", Cause.BAD_CHECKSUM
    if kind == "no_checksum":
        return good[:good.index("*")] + "\r\n", Cause.NO_CHECKSUM
    if kind == "missing_fields":
        keep = int(rng.choice([k for k in range(1, len(fields)) if k not in COUNTS[formatter]]))
        return with_checksum(",".join([address] + fields[:keep])), Cause.FIELD_COUNT
    if kind == "empty_field" and REQUIRED[formatter]:
        i = int(rng.choice(REQUIRED[formatter]))
        fields[i] = ""
        return with_checksum(",".join([address] + fields)), Cause.MISSING_FIELD
    if kind in ("empty_field", "nan"):
        i = int(rng.choice(NUMERIC[formatter]))
        fields[i] = str(rng.choice(["nan", "NaN", "inf", "-inf", "1e308", "1E5", "1.2.3", "0x10", "--1", "+"]))
        return with_checksum(",".join([address] + fields)), Cause.MALFORMED_FIELD
    if kind == "huge":
        i = int(rng.choice(NUMERIC[formatter]))
        for digits in range(int(rng.integers(6, 20)), 5, -1):  # finite, beyond every field's range, the line still fits
            fields[i] = "9" * digits
            line = with_checksum(",".join([address] + fields))
            if len(line) <= 82:
                return line, Cause.OUT_OF_RANGE
        raise AssertionError(line)
    if kind == "overlong":
        n = int(rng.integers(83, 100_001))  # up to 100 kB, slices of one printable buffer at random offsets
        start = int(rng.integers(0, len(_PRINTABLE) - n + 1))
        return "$" + _PRINTABLE[start:start + n - 1], Cause.OVERLONG
    if kind == "non_ascii":
        data = rng.integers(0, 256, int(rng.integers(1, 80)), dtype=np.uint8)
        data[rng.integers(len(data))] = rng.integers(0x80, 0x100)
        return bytes(data), Cause.NON_ASCII
    if kind == "control":
        body = good[1:good.index("*")]
        i = int(rng.integers(1, len(body)))
        bad = chr(int(rng.choice([*range(0, 32), 127]))) if rng.integers(2) else str(rng.choice(list("$*!\\^~")))
        return with_checksum(body[:i] + bad + body[i + 1:]), Cause.BAD_CHARACTER
    if kind == "wrong_talker":
        return with_checksum(",".join(["QQ" + formatter] + fields)), Cause.UNKNOWN_TALKER
    if kind == "unsupported":
        return with_checksum(",".join([address[:2] + str(rng.choice(["GGA", "RMC", "HDT", "AAM", "WPL"]))] + fields)), \
            Cause.UNSUPPORTED
    if kind == "no_start":
        return chr(int(rng.choice([c for c in range(32, 127) if c != ord("$")]))) + good[1:], Cause.NO_START
    if kind == "random_bytes":
        return bytes(rng.integers(0, 256, int(rng.integers(0, 120)), dtype=np.uint8)), "any"
    raise AssertionError(kind)


KINDS = ["valid", "bad_checksum", "no_checksum", "missing_fields", "empty_field", "nan", "huge", "overlong", "non_ascii",
         "control", "wrong_talker", "unsupported", "no_start", "random_bytes"]


def test_ten_thousand_hostile_lines_raise_nothing_and_are_counted_by_cause():
    rng = np.random.default_rng(SEED)
    counter = RejectionCounter()
    expected: Counter = Counter()
    firsts = []
    for n in range(10_000):
        kind = KINDS[n % len(KINDS)]
        line, cause = _hostile(rng, kind)
        result = parse(line)  # must not raise, whatever the bytes
        if counter.record(result):
            firsts.append(result.cause)
        if cause is None:
            assert not isinstance(result, Rejection), (kind, line, result)
            expected["accepted"] += 1
        elif cause == "any":
            assert isinstance(result, (Rejection, Xte, Apb, Rmb, Htc))
            expected["random"] += 1
        else:
            assert isinstance(result, Rejection) and result.cause is cause, (kind, line, result)
            expected[cause] += 1
    random_causes = counter.total_rejected - sum(v for k, v in expected.items() if isinstance(k, Cause))
    assert counter.accepted == expected["accepted"] and random_causes == expected["random"]
    for cause in set(expected) - {"accepted", "random"}:
        assert counter.rejected[cause] >= expected[cause]  # random bytes add to some causes
    assert sorted(firsts, key=lambda c: c.name) == sorted(counter.rejected, key=lambda c: c.name)  # each cause once
    assert len(firsts) == len(set(firsts))
    assert set(counter.rejected) >= {Cause.BAD_CHECKSUM, Cause.NO_CHECKSUM, Cause.FIELD_COUNT, Cause.MISSING_FIELD,
                                     Cause.MALFORMED_FIELD, Cause.OUT_OF_RANGE, Cause.OVERLONG, Cause.NON_ASCII,
                                     Cause.BAD_CHARACTER, Cause.UNKNOWN_TALKER, Cause.UNSUPPORTED, Cause.NO_START}


def test_the_predictable_kinds_alone_give_exact_counts():
    """Without the random bytes every count is exact: each kind's lines go to its cause and nowhere else."""
    rng = np.random.default_rng(SEED + 9)
    counter = RejectionCounter()
    expected: Counter = Counter()
    kinds = KINDS[:-1]
    for n in range(2_600):
        line, cause = _hostile(rng, kinds[n % len(kinds)])
        counter.record(parse(line))
        expected[cause] += 1
    assert counter.accepted == expected.pop(None)
    assert counter.rejected == dict(expected)


def test_huge_inputs_are_rejected_without_reading_them():
    assert parse(b"$" + b"\xff" * 10_000_000).cause is Cause.OVERLONG
    assert parse("x" * 100_000).cause is Cause.OVERLONG
    assert parse(b"\x00" * 81).cause is Cause.OVERLONG  # 81 without a line end is 83 with it
