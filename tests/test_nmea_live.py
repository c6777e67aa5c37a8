"""The NMEA gateway on a live graph (issue 24): a chart plotter's view of the ship, its orders, a hostile client.

One live graph, ``bringup.py --live`` of the cruise ship (autopilot only, sea state 3, starting on 030) at
20x real time with ``--nmea udp://127.0.0.1:P --nmea tcp://127.0.0.1:Q``, takes in order:

1. a TCP client (an INS) sends one HTC of heading 045; the ship turns to it. The test reads both
   output streams meanwhile (pynmea2, ``tests/nmea_reference.py``).
2. the INS selects track mode (an HTC in steering mode T), and a plotter on UDP sends what
   OpenCPN's autopilot output sends while a two-waypoint route is active (RMB, RMC, APB, XTE, twice
   a wall second), computed from the gateway's own GGA: a leg from the ship's position on 050; the
   track mode follows it.
3. meanwhile a hostile TCP client sends 10,000 malformed lines (bad checksums, missing fields, NaN,
   1e308, lines of up to 100 kB, binary, control characters, ...; ``tests/test_nmea_parse.py``'s
   kinds) as fast as it can, then a burst of 250 valid XTEs (a flood), and a UDP client 200 binary
   datagrams.

Every assertion reads the streams, the MCAP log and the summary of that one run.
"""

from __future__ import annotations

import math
import os
import socket
import threading
import time
from collections import Counter
from datetime import date, datetime

import numpy as np
import pymap3d
import pymap3d.vincenty
import pytest

import nmea_reference
from live_session import Bridge, client_context
from ship_base.geodesy import DEFAULT_DATUM
from ship_base.units import DEG_PER_MIN, KNOT, NMI, NS
from ship_bridge.bag import read_messages
from ship_bridge.run import LiveGraph
from ship_msgs import convert as C
from ship_msgs import topics as T
from ship_nmea.encode import EPOCH
from test_nmea_parse import KINDS, _hostile, apb_fields, htc_fields, render, rmb_fields, xte_fields
from ship_msgs.routes import read_route_joints

pytestmark = pytest.mark.graph

RTF = 20.0
HEADING0, ORDER, LEG = 30.0, 45.0, 50.0  # deg: the start, the HTC's heading, the plotter's leg
LEG_M = 8000.0  # m, from the ship's position when the route is activated
ON_LEG = 160.0  # sim s sailed on the leg
HOSTILE = 10_000
FLOOD = 250
LIMIT = 150.0  # m: config/autopilot/cruise.yaml's cross_track_limit_m
#: A timing, as tests/test_hostile.py's: asserted on a quiet host only (SHIP_BRIDGE_HOSTILE=full, scripts/bench_hostile.py).
FULL = os.environ.get("SHIP_BRIDGE_HOSTILE") == "full"


def free_port(kind=socket.SOCK_STREAM, pair: bool = False) -> int:
    """A free port on 127.0.0.1 (and the next one too, with ``pair``: the UDP endpoint listens on port + 1)."""
    while True:
        with socket.socket(socket.AF_INET, kind) as a, socket.socket(socket.AF_INET, kind) as b:
            a.bind(("127.0.0.1", 0))
            port = a.getsockname()[1]
            if not pair:
                return port
            try:
                b.bind(("127.0.0.1", port + 1))
            except OSError:
                continue
            return port


class Stream:
    """A reader thread: every line from a socket, in order (``recv`` gives a datagram or a piece of the TCP stream)."""

    def __init__(self, sock: socket.socket, timeout: float | None = 0.2):
        self.sock = sock
        self.timeout = timeout  # the socket's, for its writers too (None: blocking, for a sendall of megabytes)
        self.lines: list[str] = []
        self.times: list[float] = []  # wall time each line came
        self._partial = b""
        self._stop = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        self.sock.settimeout(self.timeout)
        while not self._stop:
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                continue
            except OSError:
                return
            if not data and self.sock.type == socket.SOCK_STREAM:
                return  # the other side closed
            *complete, self._partial = (self._partial + data).split(b"\r\n")
            self.times += [time.monotonic()] * len(complete)
            self.lines += [line.decode("ascii") for line in complete]

    def last(self, kind: str):
        """The latest sentence of ``kind`` (pynmea2), or None."""
        line = next((line for line in reversed(self.lines[-200:]) if line[3:6] == kind), None)
        return None if line is None else nmea_reference.parse(line)

    def stop(self) -> None:
        self._stop = True
        self.thread.join(timeout=5)


def connect(port: int, timeout: float = 30.0) -> socket.socket:
    end = time.monotonic() + timeout
    while True:
        try:
            return socket.create_connection(("127.0.0.1", port), timeout=5)
        except ConnectionRefusedError:
            if time.monotonic() > end:
                raise
            time.sleep(0.05)


class Plotter:
    """OpenCPN's autopilot output for an active route W1 -> W2, from the ship's position as the gateway's GGA gives it."""

    def __init__(self, stream: Stream, send, w1: tuple[float, float], w2: tuple[float, float]):
        self.stream, self.send, self.w1, self.w2 = stream, send, w1, w2
        self.bearing = pymap3d.vincenty.vdist(*w1, *w2)[1]  # origin to destination, at the origin
        self.sent = 0
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def lines(self) -> list[bytes]:
        gga = self.stream.last("GGA")
        lat, lon = gga.latitude, gga.longitude
        n, e, _ = pymap3d.geodetic2ned(lat, lon, 0.0, *self.w1, 0.0)
        a = math.radians(self.bearing)
        xte_nm = (-math.sin(a) * n + math.cos(a) * e) / NMI  # + to starboard of the leg: steer left
        rng, brg = pymap3d.vincenty.vdist(lat, lon, *self.w2)
        return [render("EC", "RMB", rmb_fields(xte_nm, "001", "002", *self.w2, rng / NMI, brg, 13.0, False)).encode(),
                render("EC", "RMC", ["120000.00", "A", "5230.0", "N", "00354.0", "E", "22.8", "60.0", "210625", "", "", "A"]).encode(),
                render("EC", "APB", apb_fields(xte_nm, False, False, self.bearing, "002", brg, brg)).encode(),
                render("EC", "XTE", xte_fields(xte_nm)).encode()]

    def _run(self) -> None:
        while not self._stop.wait(0.5):  # the plotter's pace: twice a wall second
            for line in self.lines():
                self.send(line)
                self.sent += 1

    def stop(self) -> None:
        self._stop.set()
        self.thread.join(timeout=5)


def hostile_lines(seed: int = 24) -> tuple[list[bytes], Counter]:
    """10,000 malformed lines and the cause each must be counted under (``test_nmea_parse``'s kinds but the valid and
    the unpredictable ones; no line end inside a line, so a stream frames them as the parser sees them; a 100 kB line
    every 40th overlong one, the others up to 1 kB)."""
    rng = np.random.default_rng(seed)
    kinds = [k for k in KINDS if k not in ("valid", "random_bytes")]
    lines, causes = [], Counter()
    overlong = 0
    while len(lines) < HOSTILE:
        kind = kinds[len(lines) % len(kinds)]
        line, cause = _hostile(rng, kind)
        data = line if isinstance(line, bytes) else line.encode("latin-1")
        if kind == "overlong":
            overlong += 1
            data = data[:100_000 if overlong % 40 == 1 else 83 + int(rng.integers(0, 1000))]
        data = data.removesuffix(b"\r\n")
        if b"\n" in data:
            continue
        lines.append(data + b"\r\n")
        causes[cause.name.lower()] += 1
    return lines, causes


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("nmea")
    udp, tcp = free_port(socket.SOCK_DGRAM, pair=True), free_port()
    plotter_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    plotter_sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)  # some seconds of datagrams for a reader held back
    plotter_sock.bind(("127.0.0.1", udp))  # the plotter's UDP input, before the gateway sends to it
    scenario = {"name": "nmea_live", "vessel": "cruise_ship", "controllers": [T.AUTOPILOT], "initial_heading_deg": HEADING0, "seed": 1,
                "waves": {"kind": "irregular", "significant_height_m": 0.88, "modal_period_s": 7.5, "direction_deg": 90.0}}
    graph = LiveGraph(log_dir=tmp / "logs", scenario=scenario, rtf=RTF,
                      extra=["--nmea", f"udp://127.0.0.1:{udp}", "--nmea", f"tcp://127.0.0.1:{tcp}"]).start()
    out: dict = {"udp_port": udp}
    with client_context(graph) as context:
        ins = connect(tcp)
        streams = {"udp": Stream(plotter_sock), "tcp": Stream(ins)}
        bridge = Bridge(context, RTF)
        bridge.until(lambda: bridge.t > 1.0 and streams["tcp"].last("GGA") is not None, 60, "the graph's first second")
        ins.sendall(render("EC", "HTC", htc_fields(mode="H", hts=ORDER)).encode())
        heading = lambda: float(streams["tcp"].last("HDT").heading)  # noqa: E731
        bridge.until(lambda: bridge.courses and bridge.courses[-1] == pytest.approx(ORDER), 10, "the HTC's order to be announced")
        bridge.until(lambda: abs(heading() - ORDER) < 1.0, 30, f"the ship on {ORDER:03.0f} (heading {heading():.1f})")
        out["turned_at"] = bridge.t
        bridge.sail(5.0)
        # the route: the INS selects track mode (an HTC in steering mode T), and a plotter sends the route it has active, a
        # leg from the ship's position 8 km on 050, over UDP
        ins.sendall(render("EC", "HTC", htc_fields(mode="T")).encode())
        gga = streams["tcp"].last("GGA")
        w1 = (gga.latitude, gga.longitude)
        w2 = pymap3d.vincenty.vreckon(*w1, LEG_M, LEG)
        udp_out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        plotter = Plotter(streams["tcp"], lambda line: udp_out.sendto(line, ("127.0.0.1", udp + 1)), w1, w2)
        bridge.until(lambda: bridge.courses[-1] == pytest.approx(LEG, abs=0.2), 15, "the leg's course to be announced")
        out.update(w1=w1, w2=w2, leg_at=bridge.t)
        # a hostile client while the ship follows the leg
        lines, out["hostile_causes"] = hostile_lines()
        wall0 = time.monotonic()
        with connect(tcp) as vandal:
            drained = Stream(vandal, timeout=None)  # the vandal's share of the output, read until the gateway closes its side
            vandal.sendall(b"".join(lines))
            vandal.sendall(render("EC", "XTE", xte_fields(0.01)).encode() * FLOOD)
            for row in np.random.default_rng(3).integers(0x80, 0x100, (200, 60), dtype=np.uint8):
                udp_out.sendto(row.tobytes() + b"\r\n", ("127.0.0.1", udp + 1))
            vandal.shutdown(socket.SHUT_WR)  # the gateway reads to this end, then closes: every line was taken
            bridge.until(lambda: not drained.thread.is_alive(), 60, "the gateway to take the hostile lines")
        out["flood"] = (wall0, time.monotonic())
        bridge.sail_to(out["leg_at"] + ON_LEG)
        plotter.stop()
        out["plotter_lines"] = plotter.sent
        out["result"] = graph.stop(timeout=60)
        for s in streams.values():
            s.stop()
        out["streams"] = {k: s.lines for k, s in streams.items()}
        out["arrivals"] = streams["tcp"].times
        for sock in (ins, udp_out, plotter_sock):
            sock.close()
    return out


def _log(session):
    return session["result"].check().log


def _states(session) -> dict[int, dict]:
    """``{stamp ns: joints}`` of the graph's states in the log (read once)."""
    if "states" not in session:
        session["states"] = dict(C.read_joint_state(m) for _, _, m in read_messages(_log(session), [T.STATE.name]))
    return session["states"]


def _zda_time(s) -> int:
    """The sim time [ns] of a ZDA (its UTC from the gateway's epoch, docs/nmea.md)."""
    when = datetime.combine(date(int(s.year), int(s.month), int(s.day)), s.timestamp, tzinfo=EPOCH.tzinfo)
    return round((when - EPOCH).total_seconds() * 10) * NS // 10


def _blocks(lines: list[str]) -> list[tuple[int, list]]:
    """The stream cut at each ZDA: ``(sim time ns of the ZDA, [the sentences up to the next ZDA])``, complete blocks only."""
    out, current = [], None
    for line in lines:
        s = nmea_reference.parse(line)
        if s.sentence_type == "ZDA":
            current = (_zda_time(s), [])
            out.append(current)
        if current is not None:
            current[1].append(s)
    return out[:-1]  # the last one may be cut by the stop


def test_the_run_ended_cleanly_and_the_gateway_served_both_streams(session):
    summary = session["result"].check().summary
    assert summary["child_failures"] == [] and not summary["incomplete"]
    assert "Traceback" not in session["result"].stderr, session["result"].stderr[-3000:]
    nmea = summary["nodes"][T.NMEA]
    assert nmea["foreign_inputs"] == 0 and nmea["sockets"]["clients_accepted"] == 2
    assert all(len(session["streams"][k]) > 1000 for k in ("udp", "tcp"))


RATES = {"HDT": 10, "THS": 10, "ROT": 10, "RSA": 5, "XDR": 10, "GGA": 1, "RMC": 1, "VTG": 1, "VHW": 1, "HTD": 1}  # per sim s


def _parsed_blocks(session, kind: str) -> list[tuple[int, Counter]]:
    """Every line of the stream checked (its checksum, by hand and by pynmea2), and the sentences of each sim second."""
    lines = session["streams"][kind]
    for line in lines:
        assert line.startswith("$") and len(line) + 2 <= 82 and int(line[-2:], 16) == nmea_reference.xor(line), line
        nmea_reference.parse(line)  # pynmea2, the checksum required
    return [(t_ns, Counter(s.sentence_type for s in sentences)) for t_ns, sentences in _blocks(lines)]


def test_the_tcp_stream_parses_with_valid_checksums_and_comes_at_the_configured_rates(session):
    blocks = _parsed_blocks(session, "tcp")
    assert len(blocks) > 100
    for t_ns, counts in blocks:
        assert {k: counts[k] for k in RATES} == RATES, (t_ns / NS, counts)
    assert [t for t, _ in blocks] == list(range(blocks[0][0], blocks[-1][0] + 1, NS))  # every sim second, none missed


def test_the_udp_stream_parses_with_valid_checksums_and_loses_at_most_a_few_datagrams(session):
    """UDP may lose a datagram (a reader the host holds back, its socket's buffer full): what came is checked, and
    no sim second holds more than its rates."""
    blocks = _parsed_blocks(session, "udp")
    assert len(blocks) > 100
    complete = sum({k: counts[k] for k in RATES} == RATES for _, counts in blocks)
    assert all(counts[k] <= n for _, counts in blocks for k, n in RATES.items())
    print(f"UDP: {complete} of {len(blocks)} sim seconds complete")
    assert complete >= 0.9 * len(blocks)


def _off(reading_deg: float, true_deg: float) -> float:
    """How far a direction read from a sentence is from the truth [deg], the short way round (359.97 goes out as 0.0)."""
    return abs((reading_deg - true_deg + 180.0) % 360.0 - 180.0)


def test_the_sentences_agree_with_the_logs_states_at_the_same_times(session):
    states = _states(session)
    n0, e0 = DEFAULT_DATUM.lat_deg, DEFAULT_DATUM.lon_deg
    checked = Counter()
    for t_ns, sentences in _blocks(session["streams"]["tcp"]):
        hdt = [s for s in sentences if s.sentence_type == "HDT"]
        for k, s in enumerate(hdt):  # the k-th HDT after the ZDA is the state 0.1 k s later
            j = states[t_ns + k * NS // 10]
            assert _off(float(s.heading), math.degrees(j["yaw"][0])) <= 0.05 + 1e-9
        for k, s in enumerate(x for x in sentences if x.sentence_type == "ROT"):
            assert float(s.rate_of_turn) == pytest.approx(states[t_ns + k * NS // 10]["yaw"][1] / DEG_PER_MIN, abs=0.05 + 1e-9)
        for k, s in enumerate(x for x in sentences if x.sentence_type == "RSA"):  # 5 Hz: every other state
            assert float(s.rsa_starboard) == pytest.approx(math.degrees(states[t_ns + k * NS // 5]["pod"][0]), abs=0.05 + 1e-9)
        attitude = [x for x in sentences if x.sentence_type == "XDR" and x.data[3] == "ROLL"]
        for k, s in enumerate(attitude):
            assert float(s.data[1]) == pytest.approx(math.degrees(states[t_ns + k * NS // 5]["roll"][0]), abs=0.05 + 1e-9)
            assert s.data[5] == ""  # no pitch modelled: a null field
        j = states[t_ns]
        (north, north_dot), (east, east_dot) = j["north"], j["east"]
        lat, lon, _ = pymap3d.ned2geodetic(north, east, 0.0, n0, e0, 0.0)
        gga = next(s for s in sentences if s.sentence_type == "GGA")
        assert gga.latitude == pytest.approx(lat, abs=0.5e-5 / 60 + 1e-12) and gga.longitude == pytest.approx(lon, abs=0.5e-5 / 60 + 1e-12)
        rmc = next(s for s in sentences if s.sentence_type == "RMC")
        sog, cog = math.hypot(north_dot, east_dot) / KNOT, math.degrees(math.atan2(east_dot, north_dot))
        assert float(rmc.spd_over_grnd) == pytest.approx(sog, abs=0.05 + 1e-9)
        assert _off(float(rmc.true_course), cog) <= 0.05 + 1e-9
        vtg = next(s for s in sentences if s.sentence_type == "VTG")
        assert (float(vtg.true_track), float(vtg.spd_over_grnd_kts)) == (float(rmc.true_course), float(rmc.spd_over_grnd))
        checked.update(HDT=len(hdt), GGA=1)
    assert checked["GGA"] > 100 and checked["HDT"] == 10 * checked["GGA"]
    # the autopilot's state (HTD): heading control on 045 after the HTC, track control on the leg after the plotter's route
    htd = {t_ns: next(s for s in sentences if s.sentence_type == "HTD") for t_ns, sentences in _blocks(session["streams"]["tcp"])}
    turned = [h for t, h in htd.items() if session["turned_at"] <= t / NS <= session["leg_at"] - 5.0]
    on_leg = [h for t, h in htd.items() if t / NS >= session["leg_at"] + 5.0]
    assert turned and {(h.steering_mode, h.heading_to_steer) for h in turned} == {("S", "45.0")}
    assert on_leg and {h.steering_mode for h in on_leg} == {"T"} and all(abs(float(h.track) - LEG) <= 0.2 for h in on_leg)
    rolls = [math.degrees(j["roll"][0]) for j in states.values()]
    assert max(map(abs, rolls)) > 0.1  # the sea rolls the ship: the XDR carried something to agree with


def test_an_htc_of_045_from_a_client_steered_the_ship_to_045_and_the_log_says_the_order_was_the_nmea_sides(session):
    log = _log(session)
    orders = [(t, m) for _, t, m in read_messages(log, [T.NMEA_ORDER.name])]
    assert len(orders) == 1 and math.degrees(orders[0][1].position[0]) == pytest.approx(ORDER)
    console = [(t, math.degrees(m.position[0])) for _, t, m in read_messages(log, [T.COURSE_ORDER.name])]
    assert len(console) == 1 and console[0][1] == pytest.approx(ORDER)  # the one order of the run
    # stamped with the console's time when it came; the gateway's stamp is the latest state it had read (measured
    # 2.8 s of sim time earlier at 20x real time: 0.14 s of wall time)
    assert 0 <= console[0][0] - orders[0][0] <= 30 * NS
    plant = session["result"].summary["plant"]
    assert plant["orders"] == plant["orders_nmea"] == 1
    states = _states(session)
    held = [math.degrees(j["yaw"][0]) for ns, j in states.items() if session["turned_at"] <= ns / NS <= session["leg_at"] - 5.0]
    assert held and max(abs(h - ORDER) for h in held) < 1.0


def test_the_plotters_apb_rmb_xte_made_the_ship_follow_the_leg(session):
    log = _log(session)
    legs = [read_route_joints(C.read_joint_state(m)[1]) for _, _, m in read_messages(log, [T.NMEA_ROUTE.name])]
    assert len(legs) == 1  # the plotter repeats the same leg: sent once
    n2, e2, _ = pymap3d.geodetic2ned(*session["w2"], 0.0, DEFAULT_DATUM.lat_deg, DEFAULT_DATUM.lon_deg, 0.0)
    assert legs[0][1] == pytest.approx((n2, e2), abs=0.5)  # the leg ends at the plotter's destination
    routes = [r for r in session["result"].summary["routes"] if r["source"] == T.NMEA_ROUTE.name]
    assert len(routes) == 1 and routes[0]["legs"][0]["course_deg"] == pytest.approx(LEG, abs=0.2)
    # independently of the summary: the ship's distance from the plotter's line W1 -> W2, the leg's second half
    w1 = session["w1"]
    a = math.radians(pymap3d.vincenty.vdist(*w1, *session["w2"])[1])
    late = []
    for ns, j in _states(session).items():
        if ns / NS >= session["leg_at"] + ON_LEG / 2:
            lat, lon, _ = pymap3d.ned2geodetic(j["north"][0], j["east"][0], 0.0, DEFAULT_DATUM.lat_deg, DEFAULT_DATUM.lon_deg, 0.0)
            n, e, _ = pymap3d.geodetic2ned(lat, lon, 0.0, *w1, 0.0)
            late.append(-math.sin(a) * n + math.cos(a) * e)
    assert len(late) > 500 and max(map(abs, late)) < LIMIT, max(map(abs, late))
    assert routes[0]["legs"][0]["steady_max_abs_m"] < LIMIT
    print(f"cross-track on the leg's second half: max {max(map(abs, late)):.1f} m (limit {LIMIT:g} m)")


def test_ten_thousand_hostile_lines_were_each_counted_under_their_cause_and_each_cause_alarmed_once(session):
    nmea = session["result"].summary["nodes"][T.NMEA]
    counts = nmea["input"]["rejected"]
    expected = session["hostile_causes"]
    for cause, n in expected.items():
        assert counts[cause] >= n, cause  # the UDP binary adds non_ascii lines; the plotter's RMC adds unsupported ones
    assert counts["non_ascii"] <= expected["non_ascii"] + 200
    assert counts["unsupported"] == expected["unsupported"] + session["plotter_lines"] // 4  # one RMC in four lines
    assert counts["flood"] >= FLOOD - 2 * 100 and nmea["input"]["accepted"] + counts["flood"] >= FLOOD
    alarmed = Counter()
    for _, _, m in read_messages(_log(session), [T.DIAGNOSTICS.name]):
        for name, level, _ in C.read_diagnostics(m):
            if name.startswith("nmea/rejected_input/"):
                alarmed[(name.split("/")[-1], level)] += 1
    for cause in set(expected) | {"flood"}:
        if cause != "unsupported":
            assert alarmed[(cause, 1)] >= 1 and nmea["alarms_raised"][f"rejected_input/{cause}"] == 1, cause
    assert not any(c == "unsupported" for c, _ in alarmed)  # ordinary traffic: counted, not alarmed
    alr = [line for line in session["streams"]["tcp"] if line[3:6] == "ALR" and "nmea/rejected_input/bad_checksum" in line]
    assert alr and alr[0].split(",")[3] == "A"  # the alarm on the chart plotter too, its condition active


def test_the_hostile_lines_did_not_stall_the_gateway_or_the_graph(session):
    summary = session["result"].summary
    assert set(summary["plant"]["controller_timeouts"].values()) == {0}
    # the real-time factor while the gateway took the lines: sim time (the ZDAs) over wall time (when they came); the
    # stream itself had every sim second (test_both_streams_parse_with_valid_checksums_and_come_at_their_rates)
    start, end = session["flood"]
    zda = [(w, line) for w, line in zip(session["arrivals"], session["streams"]["tcp"]) if line[3:6] == "ZDA" and start <= w <= end + 1.0]
    (w0, first), (w1, last) = zda[0], zda[-1]
    t0, t1 = (_zda_time(nmea_reference.parse(x)) for x in (first, last))
    rtf = (t1 - t0) / NS / (w1 - w0)
    print(f"the gateway took the 10,000 lines in {end - start:.2f} s; real-time factor meanwhile {rtf:.1f} of {RTF:g}")
    if FULL:
        assert rtf >= 0.8 * RTF
