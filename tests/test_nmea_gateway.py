"""The NMEA gateway's rules, ROS-free: rates and order of the output, what each input line does, the alerts, the
sockets' framing and bounds; a GPX route as a scenario's route. The live gateway: ``tests/test_nmea_live.py``."""

from __future__ import annotations

import math
import socket
import time
from collections import Counter, deque

import pytest

import nmea_reference
from ship_base.alarms import Level
from ship_base.config import ConfigError, load
from ship_base.geodesy import DEFAULT_DATUM
from ship_base.units import DEG, NMI, NS
from ship_bridge.nmea_io import MAX_UNSENT, NmeaSockets, Overlong, _Reader, endpoint
from ship_nmea.gateway import AlertBoard, AutopilotReport, GatewayConfig, Instruments, sentences_at
from ship_nmea.plotter_input import HeadingOrder, InputCore, LegOrder
from test_nmea_parse import apb_fields, htc_fields, render, rmb_fields, xte_fields
from ship_msgs import routes

CFG = GatewayConfig()
INST = Instruments(heading=30.0 * DEG, rate_of_turn=-0.2 * DEG, north=1000.0, east=-500.0, sog=7.0, cog=31.0 * DEG, stw=7.0,
                   steering=-5.2 * DEG, actuators=(("FIN", 3.0 * DEG),), roll=2.3 * DEG)
AP = AutopilotReport(track_mode=False, set_course=45.0 * DEG, command=-5.0 * DEG, steering_limit=35.0 * DEG,
                     off_heading_limit=10.0 * DEG, turn_rate=None, off_track_limit=150.0)


# ---- output --------------------------------------------------------------------------------
def _stream(seconds: float) -> list[tuple[int, str]]:
    return [(k, line) for k in range(int(seconds * 10)) for line in sentences_at(k * NS // 10, INST, CFG, DEFAULT_DATUM, AP)]


def test_each_sentence_goes_out_at_its_configured_rate_in_sim_time():
    counts = Counter(nmea_reference.parse(line).sentence_type for _, line in _stream(10.0))
    periods = {"HDT": 0.1, "THS": 0.1, "ROT": 0.1, "RSA": 0.2, "GGA": 1.0, "RMC": 1.0, "VTG": 1.0, "ZDA": 1.0, "VHW": 1.0, "HTD": 1.0}
    assert {k: counts[k] for k in periods} == {k: round(10.0 / p) for k, p in periods.items()}
    assert counts["XDR"] == 2 * round(10.0 / 0.2)  # attitude (ROLL, PTCH) and the other actuators (FIN), each at 5 Hz


def test_every_line_parses_with_its_checksum_and_the_position_group_leads_its_state():
    stream = _stream(3.0)
    for _, line in stream:
        assert line.endswith("\r\n") and len(line) <= 82
        assert int(line[-4:-2], 16) == nmea_reference.xor(line)
        nmea_reference.parse(line.strip())
    firsts = {}
    for k, line in stream:
        firsts.setdefault(k, line)
    assert all(firsts[k].startswith("$GPZDA") for k in firsts if k % 10 == 0)
    assert not any(firsts[k].startswith("$GPZDA") for k in firsts if k % 10)


def test_the_values_go_in_their_fields_with_the_projects_signs():
    lines = {nmea_reference.parse(line.strip()).sentence_type + str(i): nmea_reference.parse(line.strip())
             for i, line in enumerate(sentences_at(0, INST, CFG, DEFAULT_DATUM, AP))}
    by = {k[:3]: v for k, v in reversed(list(lines.items()))}  # the first of each type
    assert float(by["HDT"].heading) == 30.0 and float(by["ROT"].rate_of_turn) == -12.0  # deg/min, "-" bow to port
    assert float(by["RSA"].rsa_starboard) == -5.2
    lat, lon = DEFAULT_DATUM.to_geodetic(INST.north, INST.east)
    assert by["GGA"].latitude == pytest.approx(lat, abs=1e-5 / 60) and by["GGA"].longitude == pytest.approx(lon, abs=1e-5 / 60)
    assert float(by["RMC"].spd_over_grnd) == 13.6 and float(by["RMC"].true_course) == 31.0
    assert float(by["VHW"].water_speed_knots) == 13.6
    xdr = [v for k, v in lines.items() if k.startswith("XDR")]
    assert [x.data[3::4] for x in xdr] == [["FIN"], ["ROLL", "PTCH"]] and xdr[1].data[1] == "2.3" and xdr[1].data[5] == ""
    assert by["HTD"].steering_mode == "S" and by["HTD"].heading_to_steer == "45.0" and by["HTD"].rudder_direction == "L"


def test_a_period_off_the_control_period_is_refused():
    with pytest.raises(ValueError, match="rudder_period_s: 0.25 s is not a whole number of the vessel's 0.1 s"):
        load(GatewayConfig, {"rudder_period_s": 0.25}).check_periods(0.1)


# ---- alerts --------------------------------------------------------------------------------
def test_alarms_go_out_as_alr_on_change_and_active_ones_every_repeat():
    board = AlertBoard(repeat=30.0)
    first = board.update(10.0, [("autopilot/off_heading", 1, "off heading by 12 deg"), ("plant/rejected_input", 1, "x")])
    assert [nmea_reference.parse(line.strip()).alarm_num for line in first] == ["001", "002"]
    assert first[0].startswith("$AGALR,080010.00,001,A,V,autopilot/off_heading: off heading") and first[1].startswith("$IIALR")
    assert board.update(12.0, [("autopilot/off_heading", 1, "still")]) == []  # the same level: no change
    assert board.due(39.9) == [] and len(board.due(40.0)) == 2 and board.due(41.0) == []
    cleared = board.update(50.0, [("autopilot/off_heading", 0, "back")])
    assert cleared[0].startswith("$AGALR,080050.00,001,V,V,")
    assert [line[7:27] for line in board.due(70.0)] == ["080010.00,002,A,V,pl"]  # the one still active, from its raising


# ---- input ---------------------------------------------------------------------------------
def _core(**changes) -> InputCore:
    return InputCore(load(GatewayConfig, {"order_interval_s": 1.0, **changes}), DEFAULT_DATUM)


HTC_045 = render("EC", "HTC", htc_fields(mode="H", hts=45.0)).encode()


def test_an_htc_heading_is_one_order_and_its_repeats_are_not_orders_again():
    core = _core()
    core.line(HTC_045, 100.0, 1.0)
    assert core.take(100.0) == HeadingOrder(pytest.approx(45.0 * DEG)) and not core.track
    core.line(HTC_045, 102.0, 3.0)
    assert core.take(102.0) is None  # the standing order repeated
    core.announced(90.0 * DEG)  # someone else ordered 090
    core.line(HTC_045, 104.0, 5.0)
    assert core.take(104.0) == HeadingOrder(pytest.approx(45.0 * DEG))
    assert core.accepted == 3 and core.rejected == 0


def test_orders_come_at_most_one_per_interval_and_the_latest_wins():
    core = _core()
    for i, hts in enumerate((10.0, 20.0, 30.0)):
        core.line(render("EC", "HTC", htc_fields(mode="S", hts=hts)).encode(), 100.0 + 0.1 * i, 1.0)
        if i == 0:
            assert core.take(100.0) == HeadingOrder(pytest.approx(10.0 * DEG))
    assert core.take(100.5) is None
    assert core.take(101.0) == HeadingOrder(pytest.approx(30.0 * DEG)) and core.take(102.0) is None


@pytest.mark.parametrize("fields, reason", [
    (htc_fields(mode="H", hts=45.0, status="R"), "a report"),
    (htc_fields(rudder_deg=5.0, mode="R"), "rudder orders are the helmsman's"),
    (htc_fields(mode="H"), "no heading to steer"),
    (htc_fields(mode="H", hts=45.0)[:-1] + ["M"], "magnetic"),
])
def test_an_htc_the_gateway_cannot_act_on_is_counted_and_alarmed(fields, reason):
    core = _core()
    core.line(render("EC", "HTC", fields).encode(), 100.0, 1.0)
    assert core.take(100.0) is None and core.counts == {"not_taken": 1}
    assert reason in core.panel.active["rejected_input/not_taken"].message


def _plotter(core: InputCore, now: float, dest=(52.55, 4.0), bearing=75.0, dest_id="002", range_nm=3.0) -> None:
    """What OpenCPN's autopilot output sends once a second: RMB, RMC (not taken), APB, XTE."""
    core.line(render("EC", "RMB", rmb_fields(0.01, "001", dest_id, dest[0], dest[1], range_nm, bearing, 13.0, False)).encode(), now, 1.0)
    core.line(render("EC", "RMC", ["081234.30", "A", "5230.0", "N", "00354.0", "E", "13.6", "30.2", "210625", "", "", "A"]).encode(), now, 1.0)
    core.line(render("EC", "APB", apb_fields(0.01, False, False, bearing, dest_id, bearing, bearing)).encode(), now, 1.0)
    core.line(render("EC", "XTE", xte_fields(0.01)).encode(), now, 1.0)


def test_apb_and_rmb_of_one_destination_make_a_leg_on_its_bearing_through_its_position():
    core = _core()
    _plotter(core, 100.0)
    leg = core.take(100.0)
    assert isinstance(leg, LegOrder) and leg.destination_id == "002"
    assert leg.destination == pytest.approx(DEFAULT_DATUM.to_ned(52.55, 4.0), abs=1e-6)
    back = (leg.destination[0] - leg.origin[0], leg.destination[1] - leg.origin[1])
    assert math.degrees(math.atan2(back[1], back[0])) == pytest.approx(75.0)
    assert math.hypot(*back) == pytest.approx(3.0 * NMI + NMI)  # the range and a mile behind the ship
    _plotter(core, 101.0, range_nm=2.9)
    assert core.take(101.0) is None  # the same leg, the ship nearer: nothing new
    _plotter(core, 102.0, dest=(52.6, 4.1), dest_id="003", bearing=30.0)
    assert core.take(102.0).destination_id == "003"
    assert core.counts == {"unsupported": 3} and not core.panel.active  # RMC is ordinary traffic: counted, not alarmed


def test_a_heading_order_stops_the_legs_until_an_htc_selects_track_mode_again():
    core = _core()
    _plotter(core, 100.0)
    assert isinstance(core.take(100.0), LegOrder)
    core.line(HTC_045, 101.0, 2.0)
    assert core.take(101.0) == HeadingOrder(pytest.approx(45.0 * DEG))
    _plotter(core, 102.0, dest_id="003")
    assert core.take(102.0) is None  # heading mode: the plotter's legs are not steered
    core.line(render("EC", "HTC", htc_fields(mode="T")).encode(), 103.0, 3.0)
    _plotter(core, 103.0, dest_id="003")
    assert core.take(103.0).destination_id == "003"


def test_a_silent_plotter_raises_track_input_lost_and_clears_it_when_it_is_back():
    core = _core(track_input_timeout_s=10.0)
    _plotter(core, 100.0)
    core.take(100.0)
    core.tick(109.0, 9.0)
    assert not core.panel.is_active("track_input_lost")
    core.tick(110.5, 10.5)
    assert core.panel.active["track_input_lost"].level == Level.WARN
    _plotter(core, 111.0)
    core.tick(111.0, 11.0)
    assert not core.panel.is_active("track_input_lost")


def test_each_cause_is_counted_per_line_and_alarmed_once_and_clears():
    core = _core(rejected_clear_s=10.0)
    good = render("EC", "XTE", xte_fields(0.1)).encode()
    for t in range(5):
        core.line(good[:-4] + b"00\r\n", 100.0, float(t))  # a bad checksum
    core.line(b"\xff\xfe binary", 100.0, 5.0)
    core.overlong(100_000, 100.0, 5.0)
    assert core.counts == {"bad_checksum": 5, "non_ascii": 1, "overlong": 1}
    assert core.panel.raised_count == {"rejected_input/bad_checksum": 1, "rejected_input/non_ascii": 1, "rejected_input/overlong": 1}
    assert core.panel.active["rejected_input/bad_checksum"].values == (("count", "5"),)
    core.tick(100.0, 13.9)
    assert core.panel.is_active("rejected_input/bad_checksum")
    core.tick(100.0, 14.0)  # 10 s after the last bad checksum; the others came at 5 s
    assert sorted(core.panel.active) == ["rejected_input/non_ascii", "rejected_input/overlong"]
    core.tick(100.0, 15.0)
    assert not core.panel.active


def test_valid_lines_beyond_the_rate_are_a_flood_counted_and_not_acted_on():
    core = _core(max_lines_per_second=100)
    xte = render("EC", "XTE", xte_fields(0.1)).encode()
    for _ in range(150):
        core.line(xte, 100.5, 1.0, peer="a")
    for _ in range(20):
        core.line(xte, 100.6, 1.0, peer="b")  # another peer has its own rate
    core.line(xte, 101.0, 1.0, peer="a")  # the next second
    assert core.accepted == 121 and core.counts == {"flood": 50}
    assert core.panel.raised_count == {"rejected_input/flood": 1}


# ---- sockets -------------------------------------------------------------------------------
@pytest.mark.parametrize("text, match", [("ftp://127.0.0.1:1", "expected udp://HOST:PORT"), ("udp://127.0.0.1", "a port 1..65534"),
                                         ("tcp://:10110", "expected"), ("udp://127.0.0.1:65535", "a port 1..65534"),
                                         ("tcp://127.0.0.1:10110/x", "expected")])
def test_a_bad_endpoint_is_refused_naming_what_is_expected(text, match):
    with pytest.raises(ValueError, match=match):
        endpoint(text)
    assert str(endpoint("udp://127.0.0.1:10110")) == "udp://127.0.0.1:10110" and endpoint("tcp://localhost:2000").loopback


def test_framing_cuts_an_overlong_line_once_and_drops_it_to_its_end():
    out: deque = deque()
    reader = _Reader("p")
    reader.feed(b"$ECXTE,A*00\r\n$" + b"x" * 50_000, out)
    reader.feed(b"y" * 50_000 + b"\r\n$ECXTE,B", out)
    reader.feed(b"*00\r\n\n", out)
    assert [line for _, line in out] == [b"$ECXTE,A*00\r\n", Overlong(83), b"$ECXTE,B*00\r\n", b"\n"]
    out.clear()
    reader.feed(b"no line end in a datagram", out, end_is_line=True)
    assert [line for _, line in out] == [b"no line end in a datagram"]


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _until(cond, what: str, timeout: float = 5.0) -> None:
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        time.sleep(0.005)
    assert cond(), f"timed out waiting for {what}"


def test_udp_sends_a_datagram_per_sentence_and_listens_on_the_next_port():
    port = _free_port()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as plotter:
        plotter.bind(("127.0.0.1", port))
        plotter.settimeout(5)
        io = NmeaSockets([endpoint(f"udp://127.0.0.1:{port}")])
        try:
            lines = sentences_at(0, INST, CFG, DEFAULT_DATUM)
            io.send(lines)
            assert [plotter.recv(100).decode() for _ in lines] == lines
            plotter.sendto(HTC_045 + HTC_045[:10], ("127.0.0.1", port + 1))
            got: list = []
            _until(lambda: got.extend(line for _, line in io.lines()) or len(got) == 2, "the datagram's lines")
            assert got == [HTC_045, HTC_045[:10]]
        finally:
            io.close()


def test_tcp_serves_its_clients_refuses_one_too_many_and_drops_one_that_does_not_read():
    port = _free_port()
    io = NmeaSockets([endpoint(f"tcp://127.0.0.1:{port}")], max_clients=2)
    clients = []
    try:
        clients += [socket.create_connection(("127.0.0.1", port), timeout=5) for _ in range(3)]
        a, b, c = clients
        _until(lambda: list(io.lines()) == [] and io.stats["clients_accepted"] + io.stats["clients_refused"] == 3, "three connections")
        assert io.stats["clients_refused"] == 1 and c.recv(10) == b""  # the third closed at once
        a.sendall(HTC_045)
        got: list = []
        _until(lambda: got.extend(io.lines()) or got, "a's line")
        assert got[0][1] == HTC_045 and got[0][0][0] == "tcp"
        io.send(["$HEHDT,30.0,T*1C\r\n"])
        assert a.recv(100) == b"$HEHDT,30.0,T*1C\r\n" and b.recv(100) == b"$HEHDT,30.0,T*1C\r\n"
        a.close()
        _until(lambda: list(io.lines()) == [] and len(io.clients) == 1, "a's leaving")
        block = ["$HEHDT,30.0,T*1C\r\n" * 100]  # b never reads again: its share grows until it is dropped
        for _ in range(100 * MAX_UNSENT // len(block[0])):
            io.send(block)
            if io.stats["clients_dropped"]:
                break
        assert io.stats["clients_dropped"] == 1 and not io.clients
    finally:
        io.close()
        for sock in clients:
            sock.close()


# ---- a GPX route as a scenario's route ------------------------------------------------------
def test_a_gpx_route_is_a_scenarios_route_and_sails_as_the_same_waypoints_do(tmp_path):
    import numpy as np

    from ship_autopilot.supervision import AutopilotConfig
    from ship_base.config import load_file, resolve
    from ship_bridge.reproduce.track import simulate
    from ship_sim.scenario import load_scenario

    gpx = load_scenario("track_ore_gpx")
    yaml_route = load_scenario("track_ore_calm")
    assert np.abs(gpx.track_route().waypoints - yaml_route.track_route().waypoints).max() < 1e-4  # 0.1 mm
    settings = load_file(AutopilotConfig, resolve(gpx.autopilot, "autopilot"))
    a, b = simulate(gpx, settings, 900.0), simulate(yaml_route, settings, 900.0)  # through the first wheel-over (770 s)
    assert a.leg.max() == 1 and np.abs(a.cross_track - b.cross_track).max() < 1e-3


def test_a_scenario_gives_its_route_once_and_names_a_bad_gpx(tmp_path):
    from ship_sim.scenario import load_scenario

    base = "vessel: ore_carrier\nduration_s: 10\nautopilot: ore_track\n"
    both = tmp_path / "both.yaml"
    both.write_text(base + "route_gpx: ore_zigzag\nroute: [{north_m: 0, east_m: 0}, {north_m: 100, east_m: 0}]\n")
    with pytest.raises(ConfigError, match="route_gpx: a scenario gives its route as route or as route_gpx; found both"):
        load_scenario(both)
    (tmp_path / "r.gpx").write_text("<gpx><rte><rtept lat=")
    bad = tmp_path / "bad.yaml"
    bad.write_text(base + "route_gpx: r.gpx\n")
    with pytest.raises(ConfigError, match="route_gpx: .*r.gpx: not a readable GPX file"):
        load_scenario(bad)
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text(base + "route_gpx: nowhere\n")
    with pytest.raises(ConfigError, match="route_gpx: unknown route 'nowhere'; expected one of: ore_zigzag"):
        load_scenario(unknown)
    moved = tmp_path / "moved.yaml"
    moved.write_text(base + "route_gpx: ore_zigzag\ndatum: {lat_deg: 52.4, lon_deg: 3.9}\n")
    s = load_scenario(moved)
    assert s.datum.lat_deg == 52.4 and s.track_route().waypoints[0][0] == pytest.approx(0.1 * 60 * 1852, rel=0.01)


# ---- the graph's side: the console takes the gateway's order, the route's joints ----------------------
def test_the_console_takes_an_nmea_order_as_a_setpoint_and_refuses_a_replay():
    from ship_sim.lockstep import PlantProtocol, PlantRun, SendOrder

    p = PlantProtocol(PlantRun(lockstep=False), 0.1, ("rudder",), {"autopilot": ("rudder",)}, now=0.0)
    assert p.nmea_order(1.0, 5 * NS) == [SendOrder(1.0, 0)]
    refused = p.nmea_order(2.0, 4 * NS)  # stamped before the last one taken: a past order sent again
    assert "before that of the last NMEA order" in refused[0].text and p.console.course == 1.0
    summary = p.summary(0.0)
    assert summary["orders"] == summary["orders_nmea"] == 1 and summary["rejected_by_reason"] == {"replay": 1}


def test_a_route_goes_in_joint_names_and_comes_back_only_in_their_order():
    from ship_msgs import convert as C

    names, values = routes.route_joints([(1.0, 2.0), (3.0, 4.0)])
    assert names == ("wp0_north", "wp0_east", "wp1_north", "wp1_east") and values == (1.0, 2.0, 3.0, 4.0)
    joints = {n: (v, math.nan) for n, v in zip(names, values)}
    assert routes.read_route_joints(joints) == [(1.0, 2.0), (3.0, 4.0)]
    for bad in ({k: joints[k] for k in names[:2]}, dict(reversed(list(joints.items()))), {**joints, "wp0_north": (1e8, 0.0)}):
        with pytest.raises(C.InvalidMessage):
            routes.read_route_joints(bad)


def test_bringup_refuses_a_bad_nmea_url_and_a_port_in_use_is_named(tmp_path):
    from ship_bridge.bringup import arguments, plan

    with pytest.raises(SystemExit) as exc:
        arguments().parse_args(["--nmea", "serial:///dev/ttyS0"])
    assert exc.value.code == 2
    assert [str(e) for e in arguments().parse_args(["--nmea", "udp://127.0.0.1:10110", "--nmea", "tcp://127.0.0.1:10110"]).nmea] == \
        ["udp://127.0.0.1:10110", "tcp://127.0.0.1:10110"]
    port = _free_port()
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", port))
        taken.listen()
        with pytest.raises(ValueError, match=f"--nmea tcp://127.0.0.1:{port}: cannot open it \\(the address is in use\\)"):
            NmeaSockets([endpoint(f"tcp://127.0.0.1:{port}")])
        with pytest.raises(ConfigError, match=f"--nmea tcp://127.0.0.1:{port}: cannot open it"):  # bringup, before any node
            plan(arguments().parse_args(["--nmea", f"tcp://127.0.0.1:{port}", "--log-dir", str(tmp_path)]))
    assert not list(tmp_path.iterdir())  # no run directory


def test_a_client_that_never_ends_its_line_cannot_keep_the_reader():
    port = _free_port()
    io = NmeaSockets([endpoint(f"tcp://127.0.0.1:{port}")])
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=5) as vandal:
            _until(lambda: list(io.lines()) == [] and io.clients, "the connection")
            import threading

            sender = threading.Thread(target=vandal.sendall, args=(b"$" + b"x" * 8_000_000,))  # no line end, ever
            sender.start()
            _until(lambda: io.selector.select(0), "the first bytes")
            got = list(io.lines())
            assert got == [(got[0][0], Overlong(83))] and io.stats["bytes_read"] <= 64 * 65536  # one call: 64 reads at most
            _until(lambda: list(io.lines()) == [] and io.stats["bytes_read"] == 8_000_001, "the rest, in later calls")
            sender.join()
    finally:
        io.close()
