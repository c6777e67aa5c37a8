"""Parameters files checked by bringup before any process starts (ship_bridge.paramfiles), and bringup's refusals.

ROS-free: the checker against the run's nodes (use_sim_time, unknown keys, bad values, nodes the
run lacks, wildcards, rclpy's merge order). In process (``ros``): the checker knows exactly what the
nodes declare, and rclpy merges blocks as the checker does. Outside the process: bringup refuses
with one line, exit 2, and leaves no run directory.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from ship_base.config import ConfigError, load
from ship_bridge import paramfiles as PF
from ship_msgs import params as P
from ship_msgs import topics as T
from scenario_files import write_scenario

REPO = Path(__file__).resolve().parents[1]
BRINGUP = [sys.executable, str(REPO / "scripts" / "bringup.py")]


def _nodes(scenario_name: str) -> dict[str, PF.NodeParameters]:
    """The parameter-reading nodes of a shipped scenario, as bringup's plan builds them."""
    from ship_sim.scenario import Scenario, scenario_data
    from ship_sim.vessel import vessel_info

    mapping, where = scenario_data(scenario_name)
    scenario = load(Scenario, mapping, where)
    return PF.run_nodes(scenario, mapping, vessel_info(scenario.vessel, scenario.speed_kn))


@pytest.fixture(scope="module")
def ore():
    return _nodes("course_change_30")  # plant and autopilot


@pytest.fixture(scope="module")
def cruise():
    return _nodes("cruise_bridge_ss5")  # plant, autopilot and stabilizer


def _file(tmp_path: Path, body: dict, name: str = "params.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(body))
    return path


def _nested(flat: dict[str, Any]) -> dict:
    """``{"gains.kp": 2}`` as a dump writes it: ``{gains: {kp: 2}}``."""
    out: dict = {}
    for name, value in flat.items():
        *path, leaf = name.split(".")
        d = out
        for key in path:
            d = d.setdefault(key, {})
        d[leaf] = value
    return out


def _refused(tmp_path, nodes, body: dict, match: str) -> None:
    path = _file(tmp_path, body)
    with pytest.raises(ConfigError, match=f"^{re.escape(str(path))}: {match}") as info:
        PF.check_files([path], nodes)
    assert "\n" not in str(info.value)


# --- ROS-free: the checker ---------------------------------------------------------------------------------


@pytest.mark.parametrize("value", [True, 1, "false"])
def test_use_sim_time_other_than_false_is_refused(tmp_path, ore, value):
    _refused(tmp_path, ore, {"/autopilot": {"ros__parameters": {"gains": {"kp": 3.0}, "use_sim_time": value}}},
             r"/autopilot: use_sim_time: expected false \(or no such line\), found .*: the nodes' time is the plant's stamps")


def test_use_sim_time_false_as_every_dump_writes_it_is_taken(tmp_path, ore):
    PF.check_files([_file(tmp_path, {"/autopilot": {"ros__parameters": {"gains": {"kp": 3.0}, "use_sim_time": False}}})], ore)


def test_use_sim_time_under_a_wildcard_is_refused_too(tmp_path, ore):
    _refused(tmp_path, ore, {"/**": {"ros__parameters": {"use_sim_time": True}}}, r"/\*\*: use_sim_time: expected false \(or no such line\), found True")


def test_an_unknown_key_is_refused_with_the_nodes_parameters(tmp_path, ore):
    _refused(tmp_path, ore, {"/autopilot": {"ros__parameters": {"gains": {"kq": 3.0}}}},
             r"/autopilot: unknown parameter 'gains\.kq' \(found 3\.0\); expected the autopilot's: gains\.kd_s, gains\.kp, ")


def test_a_sea_key_of_another_vessel_is_unknown_to_this_plant(tmp_path, ore):
    _refused(tmp_path, ore, {"plant": {"ros__parameters": {"waves": {"kind": "none"}}}},
             r"plant: unknown parameter 'waves\.kind' \(found 'none'\); expected the plant's: current\.direction_deg")


@pytest.mark.parametrize("node, params, match", [
    ("/autopilot", {"gains": {"kp": "fast"}}, r"gains\.kp: expected a number, found 'fast'"),  # wrong type
    ("/autopilot", {"gains": {"kp": -1}}, r"gains\.kp: expected a non-negative proportional gain .*\(>= 0.*found -1\.0"),  # out of range
    ("/autopilot", {"off_heading_limit_deg": 50.0}, r"off_heading_limit_deg: expected an off-heading alarm limit in deg \(>= 5 and <= 30\), found 50\.0"),
    ("/autopilot", {"turn_rate": {"max_rate_deg_min": 2.0}}, r"turn_rate\.max_rate_deg_min: expected .*\(>= 5 and <= 500\), found 2\.0"),
    ("/plant", {"seed": 1.5}, r"seed: expected an integer, found 1\.5"),
    ("/plant", {"yaw_disturbance": {"std_deg_s": -1.0}}, r"yaw_disturbance\.std_deg_s: expected a yaw-rate std in deg/s .*found -1\.0"),
])
def test_a_bad_value_is_refused_by_the_nodes_own_loader(tmp_path, ore, node, params, match):
    _refused(tmp_path, ore, {node: {"ros__parameters": params}}, f"{re.escape(node)}: .*{match}")


@pytest.mark.parametrize("params, match", [
    ({"method": "lqx"}, r"/stabilizer: stabilizer\.method: expected one of 'lqr', 'fwlqr', found 'lqx'"),
    ({"actuators": ["fin", "rudder"]}, r"/stabilizer: actuators: .*expected one of 'fin', 'pod', found 'rudder' \(found \['fin', 'rudder'\]\)"),
    ({"fwlqr": {"rho": -1.0}}, r"/stabilizer: stabilizer\.fwlqr\.rho: expected a positive input weight rho .*found -1\.0"),
    ({"enabled": 1}, r"/stabilizer: enabled: expected true or false, found 1"),
])
def test_a_bad_stabilizer_value_is_refused(tmp_path, cruise, params, match):
    _refused(tmp_path, cruise, {"/stabilizer": {"ros__parameters": params}}, match)


def test_a_node_the_run_does_not_have_is_refused(tmp_path, ore):
    _refused(tmp_path, ore, {"/stabilizer": {"ros__parameters": {"method": "lqr"}}},
             r"/stabilizer: no node of this run takes parameters by this name \(keys method\); expected one of /plant, /autopilot, or /\*\*")
    _refused(tmp_path, ore, {"/ns/plant": {"ros__parameters": {"seed": 2}}}, r"/ns/plant: no node of this run")  # another namespace


def test_what_a_node_only_reports_is_ignored_from_a_file(tmp_path, cruise):
    path = _file(tmp_path, {"/plant": {"ros__parameters": {"graph_id": "gother", "mode": "live", "rtf": 5.0, "vessel": "ore_carrier"}},
                            "/stabilizer": {"ros__parameters": {"fin_limit_deg": 1000.0, "graph_id": 3}}})  # read-only: not even checked
    PF.check_files([path], cruise)


def test_a_dump_as_ros2_param_dump_writes_it_is_accepted(tmp_path, ore):
    """Every parameter the autopilot declares, nested at the dots, rclpy's own among them (use_sim_time: see above)."""
    ap = ore[T.AUTOPILOT]
    values = {p.name: p.get(ap.mapping) for p in ap.params}
    values.update({"gains.kp": 4, "turn_rate.max_rate_deg_min": 30.0, "graph_id": "g0123abcd", "steering_joint": "rudder",
                   "start_type_description_service": True})
    assert None not in values.values()
    path = _file(tmp_path, {"/autopilot": {"ros__parameters": _nested(values)}})
    PF.check_files([path], ore)
    assert ap.refusal({"gains.kp": -1.0}) is not None  # the same check refuses a bad value: this one was taken


def test_wildcard_blocks_reach_every_node_that_has_the_key(tmp_path, ore):
    path = _file(tmp_path, {"/**": {"ros__parameters": {"seed": 5, "gains": {"kp": 3.0}}}, "/*": {"ros__parameters": {"gyro_timeout_s": 3.0}}})
    PF.check_files([path], ore)  # seed is the plant's, gains.kp the autopilot's: each node takes its own
    _refused(tmp_path, ore, {"/**": {"ros__parameters": {"method": "lqr"}}},
             r"/\*\*: unknown parameter 'method' \(found 'lqr'\); expected those of plant, autopilot: ")
    _refused(tmp_path, ore, {"/**": {"ros__parameters": {"seed": -1}}}, r"/\*\* \(plant\): plant\.seed: expected a non-negative integer seed .*found -1")


def test_a_file_that_is_not_a_parameters_file_is_refused(tmp_path, ore):
    _refused(tmp_path, ore, {"/autopilot": {"gains": {"kp": 3.0}}}, r"/autopilot: expected a mapping with ros__parameters")


@pytest.mark.parametrize("pattern, node, expected", [
    ("/**", "plant", True), ("/*", "plant", True), ("plant", "plant", True), ("/plant", "plant", True), ("/**/plant", "plant", True),
    ("/plant", "autopilot", False), ("/ns/plant", "plant", False), ("/*/plant", "plant", False), ("/**", "ns/plant", True),
])
def test_block_names_match_nodes_as_rcl_matches_them(pattern, node, expected):
    assert PF.matches(pattern, node) is expected


def _ordered_pair() -> dict[str, PF.NodeParameters]:
    """A node whose settings a and b must be a < b: a check across settings."""

    def build(m: dict) -> tuple:
        if not m["a"] < m["b"]:
            raise ConfigError(f"a: expected less than b ({m['b']!r}), found {m['a']!r}")
        return m["a"], m["b"]

    return {"node": PF.NodeParameters("node", (P.Param("a", "a"), P.Param("b", "b")), {"a": 0.0, "b": 10.0}, build)}


def test_the_values_of_all_files_are_checked_together_in_rclpys_order(tmp_path):
    nodes = _ordered_pair()
    first = _file(tmp_path, {"/node": {"ros__parameters": {"a": 1.0}}}, "first.yaml")
    second = _file(tmp_path, {"/**": {"ros__parameters": {"a": 9.0, "b": 5.0}}}, "second.yaml")
    PF.check_files([second, first], nodes)  # /** first, then /node: a = 1 < b = 5
    with pytest.raises(ConfigError, match=rf"^{re.escape(str(first))}, {re.escape(str(second))}: /node: a: expected less than b \(5\.0\), "
                                          r"found 9\.0 \(the files' values together\)$"):
        PF.check_files([first, second], nodes)  # /node first, /** later wins: a = 9
    assert PF.node_values(PF.read_blocks(first) + PF.read_blocks(second), "node") == {"a": 9.0, "b": 5.0}


def test_every_controller_of_the_contract_takes_parameters_files():
    assert set(PF.CONTROLLER_PARAMETERS) == set(T.CONTROLLERS)


@pytest.mark.graph
def test_the_checker_imports_no_ros(tmp_path):
    path = _file(tmp_path, {"/**": {"ros__parameters": {"seed": 5, "method": "lqr"}}})
    code = ("import sys\nfrom ship_bridge.paramfiles import check_files, run_nodes\nfrom ship_sim.scenario import load_scenario\n"
            "from ship_sim.vessel import vessel_info\nfrom ship_sim.scenario import scenario_data\n"
            "s = load_scenario('cruise_bridge_ss5')\nm, _ = scenario_data('cruise_bridge_ss5')\n"
            f"check_files([{str(path)!r}], run_nodes(s, m, vessel_info(s.vessel, s.speed_kn)))\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'rclpy', 'rcl_interfaces', 'rosidl_parser', 'std_msgs'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


# --- in process: the checker agrees with the nodes and with rclpy ------------------------------------------


def _declared(node) -> dict[str, Any]:
    return {name: p.value for name, p in node._parameters.items()}


@pytest.fixture(scope="module")
def cruise_vessel():
    from ship_sim.vessel import load_vessel, vessel_info

    return load_vessel(vessel_info("cruise_ship", 23.0))


def _real_nodes(context, cruise_vessel):
    """The three nodes as their main() builds them on the cruise ship's bridge scenario."""
    from roll_stabilizer.config import load_stabilizer_config
    from roll_stabilizer.node import StabilizerNode, build_core, design_for
    from ship_autopilot.setup import settings_mapping
    from ship_autopilot.node import AutopilotNode
    from ship_autopilot.setup import load_autopilot
    from ship_base.config import read_yaml, resolve
    from ship_sim.lockstep import PlantRun
    from ship_sim.node import PlantNode
    from ship_sim.scenario import scenario_data, load_scenario
    from ship_msgs.auth import LinkKey
    from ship_sim.vessel import vessel_info

    s = load_scenario("cruise_bridge_ss5")
    mapping, _ = scenario_data("cruise_bridge_ss5")
    info = vessel_info(s.vessel, s.speed_kn)
    core, _ = load_autopilot(s.gains, s.autopilot, info.steering_limit, info.sample_period, 1.0, info.speed)
    key = LinkKey.generate()
    ap = AutopilotNode(core, info.steering_joint, "gtest", key, settings=settings_mapping(s.gains, s.autopilot), context=context)
    st_core, _ = build_core(load_stabilizer_config(s.stabilizer), cruise_vessel, hold_heading=False)
    st = StabilizerNode(st_core, "gtest", key, design=read_yaml(resolve(s.stabilizer, "stabilizer")), redesign=lambda c: design_for(c, cruise_vessel),
                        context=context)
    plant = PlantNode(cruise_vessel, PlantRun(lockstep=True, duration=10.0, controllers=tuple(s.controllers)), info, "gtest", key, sea=mapping,
                      context=context)
    return {T.AUTOPILOT: ap.node, T.STABILIZER: st.node, T.PLANT: plant.node}


@pytest.mark.ros
def test_the_checker_knows_every_parameter_the_nodes_declare_and_accepts_their_dumps(ros_context, cruise_vessel, cruise, tmp_path):
    nodes = _real_nodes(ros_context, cruise_vessel)
    try:
        for name, node in nodes.items():
            declared = _declared(node)
            known = {p.name for p in cruise[name].params} | set(cruise[name].info) | set(PF.RCLPY_OWN) | {PF.SIM_TIME}
            assert set(declared) == known, name
            dump = {f"/{name}": {"ros__parameters": _nested(declared)}}  # what ros2 param dump /<name> writes
            path = _file(tmp_path, dump, f"{name}.yaml")
            PF.check_files([path], cruise)  # the dump as it is, use_sim_time: false included
            dump[f"/{name}"]["ros__parameters"][PF.SIM_TIME] = True
            with pytest.raises(ConfigError, match=f"{name}: use_sim_time: expected false"):
                PF.check_files([_file(tmp_path, dump, f"{name}.yaml")], cruise)
    finally:
        for node in nodes.values():
            node.destroy_node()


@pytest.mark.ros
def test_rclpy_merges_the_blocks_of_several_files_as_the_checker_does(tmp_path):
    import rclpy
    from rclpy.node import Node

    files = [_file(tmp_path, {"/plant": {"ros__parameters": {"a": 1, "n": {"x": 1.5}}}, "/**": {"ros__parameters": {"b": 2, "c": 2}}}, "1.yaml"),
             _file(tmp_path, {"plant": {"ros__parameters": {"a": 3, "c": 3}}, "/*": {"ros__parameters": {"d": 4}}}, "2.yaml"),
             _file(tmp_path, {"/**": {"ros__parameters": {"a": 5}}, "/**/plant": {"ros__parameters": {"b": 6}}}, "3.yaml")]
    for order in (files, files[::-1], [files[1], files[0], files[2]]):
        ctx = rclpy.Context()
        rclpy.init(context=ctx, args=["--ros-args", *[a for f in order for a in ("--params-file", str(f))]])
        try:
            node = Node("plant", context=ctx, automatically_declare_parameters_from_overrides=True)
            got = {k: v for k, v in _declared(node).items() if k not in (PF.SIM_TIME, *PF.RCLPY_OWN)}
            node.destroy_node()
        finally:
            rclpy.try_shutdown(context=ctx)
        assert got == PF.node_values([b for f in order for b in PF.read_blocks(f)], "plant"), [f.name for f in order]


# --- outside the process: bringup refuses at once, with one line, and leaves nothing ---------------------


def _bringup(tmp_path: Path, *args: str) -> str:
    logs = tmp_path / "logs"
    logs.mkdir()
    proc = subprocess.run([*BRINGUP, *args, "--log-dir", str(logs)], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert list(logs.iterdir()) == []  # no run directory
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    return lines[0]


@pytest.mark.graph
def test_bringup_refuses_a_bad_parameters_file_before_any_node_starts(tmp_path):
    bad = _file(tmp_path, {"/autopilot": {"ros__parameters": {"gains": {"kp": -1.0, "kd_s": 600.0}}}}, "BAD.yaml")
    line = _bringup(tmp_path, "--scenario", "course_change_30", "--params", str(bad))
    assert re.fullmatch(rf"bringup: {re.escape(str(bad))}: /autopilot: gains\.kp: expected a non-negative proportional gain .*, found -1\.0", line), line


@pytest.mark.graph
def test_bringup_refuses_sim_time_in_a_parameters_file(tmp_path):
    bad = _file(tmp_path, {"/plant": {"ros__parameters": {"use_sim_time": True}}}, "BAD.yaml")
    line = _bringup(tmp_path, "--scenario", "course_change_30", "--params", str(bad))
    assert line.startswith(f"bringup: {bad}: /plant: use_sim_time: expected false (or no such line), found True"), line


@pytest.mark.graph
def test_bringup_refuses_an_absurd_real_time_factor_by_the_flag(tmp_path):
    line = _bringup(tmp_path, "--rtf", "1e300")
    assert line == "bringup: --rtf: expected a positive real-time factor (> 0 and <= 1000), found 1e+300", line


@pytest.mark.graph
def test_bringup_names_the_scenario_file_and_key_of_an_unknown_vessel(tmp_path):
    scenario = write_scenario(tmp_path, {"vessel": "no_such_ship", "duration_s": 10}, "ghost")
    line = _bringup(tmp_path, "--scenario", str(scenario))
    assert line.startswith(f"bringup: {scenario}: vessel: unknown vessel 'no_such_ship'; expected one of: cruise_ship, ore_carrier"), line


@pytest.mark.parametrize("args, expected", [
    (["--scenario", "no_such_scenario"], "--scenario no_such_scenario: unknown scenario 'no_such_scenario'; expected one of: "),
    (["--vessel", "no_such_ship"], "--vessel no_such_ship: unknown vessel 'no_such_ship'"),
    (["--gains", "nope"], "--gains nope: unknown gain 'nope'"),
    (["--seed", "-1"], "--seed: expected a non-negative integer seed (>= 0"),
    (["--sea", "ss5", "--hs", "50"], "--hs: expected a significant wave height in m (>= 0 and <= 20), found 50.0"),
    (["--params", "no_such_file.yaml"], "--params no_such_file.yaml: no such configuration file"),
    (["--summary-json", "/no/such/dir/s.json"], "--summary-json /no/such/dir/s.json: no such directory /no/such/dir"),
    (["--scenario", "{dir}/gains.yaml"], "{dir}/gains.yaml: gains: unknown gain 'nope'"),
    (["--scenario", "{dir}/stabilizer.yaml"], "{dir}/stabilizer.yaml: stabilizer: unknown stabilizer 'nope'"),
    (["--scenario", "{dir}/autopilot.yaml"], "{dir}/autopilot.yaml: autopilot: unknown autopilot 'nope'"),
    (["--scenario", "{dir}/live_only.yaml"], "{dir}/live_only.yaml: duration_s: a lockstep run needs a duration"),
])
def test_every_refusal_names_the_flag_or_the_file_and_key_and_leaves_no_directory(tmp_path, args, expected):
    from ship_bridge.bringup import arguments, plan

    ore = {"vessel": "ore_carrier", "duration_s": 10}
    for name, body in (("gains", {**ore, "gains": "nope"}), ("autopilot", {**ore, "autopilot": "nope"}), ("live_only", {"vessel": "ore_carrier"}),
                       ("stabilizer", {"vessel": "cruise_ship", "duration_s": 10, "controllers": ["autopilot", "stabilizer"], "stabilizer": "nope"})):
        write_scenario(tmp_path, body, name)
    logs = tmp_path / "logs"
    logs.mkdir()
    with pytest.raises(ConfigError) as info:
        plan(arguments().parse_args([*[a.format(dir=tmp_path) for a in args], "--log-dir", str(logs)]))
    assert str(info.value).startswith(expected.format(dir=tmp_path)), str(info.value)
    assert "\n" not in str(info.value) and list(logs.iterdir()) == []


def test_a_run_file_refused_after_the_directory_was_made_takes_the_directory_with_it(tmp_path, monkeypatch):
    from ship_bridge import bringup
    from ship_sim import scenario

    def refuse(*args, **kwargs):
        raise ConfigError("run.yaml: refused")

    monkeypatch.setattr(scenario, "write_run", refuse)
    logs = tmp_path / "logs"
    logs.mkdir()
    with pytest.raises(ConfigError, match="run.yaml: refused"):
        bringup.plan(bringup.arguments().parse_args(["--scenario", "course_change_30", "--log-dir", str(logs)]))
    assert list(logs.iterdir()) == []
