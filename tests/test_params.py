"""Run-time parameters: the ROS-free ParamSet, and the nodes' parameters in process (set, refused, read from a file)."""

from __future__ import annotations

import math

import pytest
import yaml

from ship_base.config import ConfigError
from ship_msgs import params
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey
from spin import spin_until

KEY = LinkKey.generate()  # the run key the nodes under test share with the test

GRAPH = "gtest"


def _set(node, name, value):
    from rclpy.parameter import Parameter

    r = node.set_parameters([Parameter(name, value=value)])[0]
    return r.successful, r.reason


# --- ROS-free -------------------------------------------------------------------------------------------


def _gains_set(applied: list):
    from ship_autopilot.pd import PDGains
    from ship_base.config import load

    ps = (params.Param("gains.kp", "Kp", within=PDGains), params.Param("gains.kd_s", "Kd", within=PDGains),
          params.Param("name", "what it is", kind=str, read_only=True))
    return params.ParamSet(ps, {"gains": {"kp": 2.0, "kd_s": 60.0}, "name": "x"}, lambda m: load(PDGains, m["gains"], "gains"), applied.append)


def test_a_change_is_loaded_by_the_files_loader_and_put_in_service():
    applied: list = []
    ps = _gains_set(applied)
    assert ps.values() == {"gains.kp": 2.0, "gains.kd_s": 60.0, "name": "x"}
    assert ps.change({"gains.kp": 3, "use_sim_time": False}) is None  # an integer is a number; others' parameters pass
    assert applied[-1].kp == 3.0 and applied[-1].kd == 60.0
    assert ps.mapping["gains"]["kp"] == 3.0
    assert ps.change({"use_sim_time": False, "graph_id": "g1"}) is None and len(applied) == 1  # nothing of ours: nothing rebuilt
    assert ps.changes == [{"t_s": None, "values": {"gains.kp": 3}}]  # no clock given: no sim time to stamp it with
    ps.clock = lambda: 12.5  # the node's latest state
    assert ps.change({"gains.kd_s": 50.0}) is None and ps.changes[-1] == {"t_s": 12.5, "values": {"gains.kd_s": 50.0}}
    assert ps.change({"gains.kd_s": -1.0}) is not None and len(ps.changes) == 2  # a refusal is no change


@pytest.mark.parametrize("values, match", [
    ({"gains.kp": -1.0}, r"kp: expected a non-negative proportional gain .*>= 0.*found -1\.0"),
    ({"gains.kd_s": "fast"}, r"gains.kd_s: expected a number, found 'fast'"),
    ({"gains.kd_s": True}, r"gains.kd_s: expected a number, found True"),
    ({"name": "y"}, r"name is read-only"),
])
def test_a_bad_change_is_refused_with_the_reason_and_changes_nothing(values, match):
    import re

    applied: list = []
    ps = _gains_set(applied)
    reason = ps.change({"gains.kp": 5.0, **values})
    assert reason is not None and re.search(match, reason), reason
    assert applied == [] and ps.mapping["gains"] == {"kp": 2.0, "kd_s": 60.0}  # all or nothing


def test_bounds_are_the_settings_bounds_in_the_file_unit():
    from ship_autopilot.reference import TurnRateReference
    from ship_base.config import bounds

    assert bounds(TurnRateReference, "max_rate_deg_min") == (5.0, 500.0, ">= 5 and <= 500")
    with pytest.raises(KeyError, match="no setting 'max_rate'"):
        bounds(TurnRateReference, "max_rate")


# --- in process: rclpy nodes on a private context -------------------------------------------------------


@pytest.fixture
def autopilot(ros_context):
    from ship_autopilot.setup import settings_mapping
    from ship_autopilot.node import AutopilotNode
    from ship_autopilot.setup import load_autopilot

    core, _ = load_autopilot("cruise_pod", "cruise", math.radians(35), 0.1, 1.0)
    ap = AutopilotNode(core, "pod", GRAPH, KEY, settings=settings_mapping("cruise_pod", "cruise"), context=ros_context)
    yield ap
    ap.node.destroy_node()


@pytest.mark.ros
def test_autopilot_parameters_are_described_with_units_and_ranges(autopilot):
    d = autopilot.node.describe_parameter("gains.kd_s")
    assert "[s]" in d.description and d.floating_point_range[0].from_value == 0.0 and d.floating_point_range[0].to_value == 1e7
    assert autopilot.node.describe_parameter("graph_id").read_only
    assert autopilot.node.get_parameter("turn_rate.max_accel_deg_s2").value == pytest.approx(0.01)


@pytest.mark.ros
def test_autopilot_gains_and_turn_rate_change_at_once(autopilot):
    from rclpy.parameter import Parameter

    assert _set(autopilot.node, "gains.kp", 0) == (True, "")  # ros2 param set sends "0" as an integer
    assert autopilot.core.gains.kp == 0.0 and autopilot.core.gains.kd == 60.0
    assert autopilot.node.get_parameter("gains.kp").type_ is Parameter.Type.DOUBLE  # still a double for describe and dump
    assert _set(autopilot.node, "turn_rate.max_rate_deg_min", 0.0) == (True, "")  # 0: stepped, as in paper 1
    assert autopilot.core.config.turn_rate is None
    ok, reason = _set(autopilot.node, "turn_rate.max_rate_deg_min", 2.0)
    assert not ok and "5..500" in reason
    ok, reason = _set(autopilot.node, "use_sim_time", True)
    assert not ok and "use_sim_time stays false" in reason
    assert _set(autopilot.node, "steering_joint", "rudder")[0] is False


def _context_with_file(tmp_path, body: dict):
    import rclpy

    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(body))
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=["--ros-args", "--params-file", str(path)])
    return ctx


@pytest.mark.ros
def test_a_parameters_file_sets_the_autopilot_before_its_first_state(tmp_path):
    import rclpy
    from rclpy.parameter import Parameter

    from ship_autopilot.setup import settings_mapping
    from ship_autopilot.node import AutopilotNode
    from ship_autopilot.setup import load_autopilot

    ctx = _context_with_file(tmp_path, {"/autopilot": {"ros__parameters": {"gains": {"kp": 4}, "graph_id": "gother", "use_sim_time": False}}})
    try:
        core, _ = load_autopilot("cruise_pod", "cruise", math.radians(35), 0.1, 1.0)
        ap = AutopilotNode(core, "pod", GRAPH, KEY, settings=settings_mapping("cruise_pod", "cruise"), context=ctx)
        assert ap.core.gains.kp == 4.0 and ap.node.get_parameter("gains.kp").value == 4
        assert ap.node.get_parameter("gains.kp").type_ is Parameter.Type.DOUBLE  # the file's `4` is the double 4.0
        assert ap.node.get_parameter("graph_id").value == GRAPH  # a dump of another run does not rename this graph
        ap.node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.mark.ros
def test_a_parameters_file_with_a_bad_value_stops_the_node_with_the_reason(tmp_path):
    import rclpy

    from ship_autopilot.setup import settings_mapping
    from ship_autopilot.node import AutopilotNode
    from ship_autopilot.setup import load_autopilot

    ctx = _context_with_file(tmp_path, {"/autopilot": {"ros__parameters": {"off_heading_limit_deg": 50.0}}})
    try:
        core, _ = load_autopilot("cruise_pod", "cruise", math.radians(35), 0.1, 1.0)
        with pytest.raises(ConfigError, match=r"parameters file: .*off_heading_limit_deg"):
            AutopilotNode(core, "pod", GRAPH, KEY, settings=settings_mapping("cruise_pod", "cruise"), context=ctx)
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.fixture(scope="module")
def cruise_vessel():
    from ship_sim.vessel import load_vessel, vessel_info

    return load_vessel(vessel_info("cruise_ship", 23.0))


def _stabilizer(cruise_vessel, context):
    from ship_base.config import read_yaml, resolve
    from roll_stabilizer.config import load_stabilizer_config
    from roll_stabilizer.node import StabilizerNode, build_core, design_for

    core, _ = build_core(load_stabilizer_config("bridge"), cruise_vessel, hold_heading=False)
    return StabilizerNode(core, GRAPH, KEY, design=read_yaml(resolve("bridge", "stabilizer")), redesign=lambda c: design_for(c, cruise_vessel),
                          context=context)


@pytest.mark.ros
def test_a_parameters_file_design_is_in_service_before_the_first_state(tmp_path, cruise_vessel):
    import rclpy

    ctx = _context_with_file(tmp_path, {"/stabilizer": {"ros__parameters": {"method": "lqr", "enabled": False}}})
    try:
        st = _stabilizer(cruise_vessel, ctx)
        assert st.redesigns == 1 and st.core.enabled is False and st._designed is None
        assert st.params.mapping["method"] == "lqr"
        st.node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.mark.ros
def test_a_stabilizer_redesign_runs_in_the_background_and_is_switched_in_at_the_next_state(ros_context, cruise_vessel):
    st = _stabilizer(cruise_vessel, ros_context)
    before = st.core.controller
    assert _set(st.node, "fwlqr.rho", 0.5) == (True, "")
    assert st.core.controller is before  # still in service until the next state
    spin_until(None, lambda: st._designed is not None, 20, "the background redesign")
    st._switch_if_designed()
    assert st.core.controller is not before and st.redesigns == 1
    ok, reason = _set(st.node, "actuators", ["fin", "rudder"])
    assert not ok and "rudder" in reason
    st.node.destroy_node()


@pytest.mark.ros
def test_the_plant_puts_a_new_sea_in_at_the_next_step(ros_context, cruise_vessel):
    from ship_sim.lockstep import PlantRun
    from ship_sim.node import PlantNode
    from ship_sim.vessel import VesselContext, load_vessel, vessel_info

    from ship_base.config import load
    from ship_sim.cruise.params import WavesConfig

    waves = {"kind": "irregular", "significant_height_m": 3.25, "modal_period_s": 9.7, "direction_deg": 90.0}
    info = vessel_info("cruise_ship", 23.0)
    vessel = load_vessel(info, VesselContext(seed=1, waves=load(WavesConfig, waves, "waves"), speed_kn=23.0))
    plant = PlantNode(vessel, PlantRun(lockstep=True, duration=10.0, controllers=(T.AUTOPILOT,)), info, GRAPH, KEY,
                      sea={"seed": 1, "waves": waves}, context=ros_context)
    assert plant.vessel.wave_elevation(50.0) != 0.0
    assert plant._new_vessel is None  # declaring its parameters (and the read-only ones after them) changed no sea
    assert _set(plant.node, "waves.kind", "none") == (True, "")
    assert plant._new_vessel is not None and plant._new_vessel.wave_elevation(50.0) == 0.0
    ok, reason = _set(plant.node, "waves.kind", "stormy")
    assert not ok and "waves.kind: expected one of 'none', 'regular', 'irregular'" in reason
    ok, reason = _set(plant.node, "seed", -3)
    assert not ok and "Min: 0" in reason
    plant.node.destroy_node()


@pytest.mark.ros
def test_the_plant_puts_a_new_current_in_at_the_next_step(ros_context, ore_carrier):
    """Set between two steps, the current moves the ship over the next period, and not the period before."""
    from ship_base.units import KNOT
    from ship_sim.lockstep import Integrate, PlantRun
    from ship_sim.node import PlantNode
    from ship_sim.position import Current, step_position
    from ship_sim.vessel import vessel_info

    plant = PlantNode(ore_carrier, PlantRun(lockstep=True, duration=10.0, controllers=(T.AUTOPILOT,)), vessel_info("ore_carrier"), GRAPH, KEY,
                      sea={"seed": 0}, context=ros_context)
    plant._do([Integrate(0, (0.0,))])
    before = plant.state.north_east
    assert _set(plant.node, "current.speed_kn", 2.0) == (True, "") and _set(plant.node, "current.direction_deg", 90.0) == (True, "")
    assert plant.model.current.speed == 0.0  # not yet: the state out was made without it
    plant._do([Integrate(100_000_000, (0.0,))])
    current = Current(speed=2.0 * KNOT, direction=math.radians(90.0))
    assert plant.model.current == current and plant.seas == 0  # a current alone keeps the vessel and its sea
    assert tuple(plant.state.north_east) == tuple(step_position(before, (0.0, 0.0), (0.0, 0.0), 7.0, 0.1, current))
    plant.node.destroy_node()


@pytest.mark.ros
def test_a_dumped_plant_file_gives_the_first_step_its_sea(tmp_path):
    """A ros2 param dump of another run's plant: its sea is this run's from the first step, its identity is not."""
    import rclpy

    from ship_sim.lockstep import PlantRun
    from ship_sim.node import PlantNode
    from ship_sim.vessel import load_vessel, vessel_info

    dump = {"/plant": {"ros__parameters": {"graph_id": "gother", "mode": "live", "rtf": 5.0, "seed": 7, "start_type_description_service": True,
                                           "use_sim_time": False, "vessel": "cruise_ship",
                                           "waves": {"kind": "regular", "amplitude_m": 0.5, "frequency_rad_s": 0.4, "direction_deg": 90.0,
                                                     "modal_period_s": 9.7, "significant_height_m": 2}}}}
    ctx = _context_with_file(tmp_path, dump)
    try:
        info = vessel_info("cruise_ship", 23.0)
        plant = PlantNode(load_vessel(info), PlantRun(lockstep=True, duration=10.0, controllers=(T.AUTOPILOT,)), info, GRAPH, KEY,
                          sea={"seed": 0}, context=ctx)
        assert plant._new_vessel is not None  # in service from the first Integrate
        assert max(abs(plant._new_vessel.wave_elevation(t)) for t in range(0, 20)) == pytest.approx(0.5, rel=0.05)
        assert plant.params.values()["seed"] == 7 and plant.node.get_parameter("graph_id").value == GRAPH
        assert plant.node.get_parameter("mode").value == "lockstep"
        plant.node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


AUTOPILOT_CHANGES = [  # (parameter, value as ros2 param set sends it, what is in service afterwards)
    ("gains.kp", 3, lambda c: c.gains.kp == 3.0),
    ("gains.kd_s", 50.0, lambda c: c.gains.kd == 50.0),
    ("turn_rate.max_rate_deg_min", 30.0, lambda c: c.config.turn_rate.max_rate == pytest.approx(math.radians(30.0) / 60.0)),
    ("turn_rate.time_constant_s", 15.0, lambda c: c.config.turn_rate.time_constant == 15.0),
    ("turn_rate.max_accel_deg_s2", 0.02, lambda c: c.config.turn_rate.max_accel == pytest.approx(math.radians(0.02))),
    ("turn_rate.max_accel_deg_s2", 0, lambda c: c.config.turn_rate.max_accel is None),
    ("off_heading_limit_deg", 12.0, lambda c: c.config.off_heading_limit == pytest.approx(math.radians(12.0)) == c.sup.config.off_heading_limit),
    ("gyro_timeout_s", 3.0, lambda c: c.config.gyro_timeout == 3.0),
]


@pytest.mark.ros
@pytest.mark.parametrize("name, value, in_service", AUTOPILOT_CHANGES, ids=[f"{n}={v}" for n, v, _ in AUTOPILOT_CHANGES])
def test_each_autopilot_parameter_is_in_service_when_the_set_returns(autopilot, name, value, in_service):
    assert _set(autopilot.node, name, value) == (True, "")
    assert in_service(autopilot.core)


def _same_sea(a, b) -> bool:
    """Two vessels in the same sea: equal steps from the same state and commands at several times."""
    import numpy as np

    x = a.initial_state()
    u = (0.0,) * len(a.command_names)
    return all(np.array_equal(a.step(t, x, u), b.step(t, x, u)) for t in (0.0, 37.3, 211.9))


@pytest.mark.ros
@pytest.mark.parametrize("vessel, start, name, value, expected", [
    ("cruise_ship", {"kind": "irregular"}, "seed", 5, {"seed": 5, "waves": {"kind": "irregular"}}),
    ("cruise_ship", {"kind": "irregular"}, "waves.significant_height_m", 4.5, {"waves": {"kind": "irregular", "significant_height_m": 4.5}}),
    ("cruise_ship", {"kind": "irregular"}, "waves.modal_period_s", 12, {"waves": {"kind": "irregular", "modal_period_s": 12.0}}),
    ("cruise_ship", {"kind": "irregular"}, "waves.direction_deg", 60.0, {"waves": {"kind": "irregular", "direction_deg": 60.0}}),
    ("cruise_ship", {"kind": "none"}, "waves.kind", "regular", {"waves": {"kind": "regular"}}),
    ("ore_carrier", None, "yaw_disturbance.std_deg_s", 0.05, {"yaw_disturbance": {"std_deg_s": 0.05}}),
    ("ore_carrier", {"std_deg_s": 0.05}, "yaw_disturbance.correlation_time_s", 5.0,
     {"yaw_disturbance": {"std_deg_s": 0.05, "correlation_time_s": 5.0}}),
])
def test_each_sea_parameter_puts_exactly_that_sea_in_for_the_next_step(ros_context, vessel, start, name, value, expected):
    from ship_base.config import load
    from ship_sim.cruise.params import WavesConfig
    from ship_sim.lockstep import PlantRun
    from ship_sim.node import PlantNode
    from ship_sim.yaw_disturbance import YawDisturbance
    from ship_sim.vessel import VesselContext, load_vessel, vessel_info

    info = vessel_info(vessel)
    key = "waves" if vessel == "cruise_ship" else "yaw_disturbance"
    sea = {"seed": 1, key: start}

    def context(s: dict) -> VesselContext:
        cfg = s.get(key)
        if key == "waves":
            return VesselContext(seed=s["seed"], waves=None if not cfg or cfg["kind"] == "none" else load(WavesConfig, cfg, "waves"))
        return VesselContext(seed=s["seed"], yaw_disturbance=load(YawDisturbance, cfg, "yaw") if cfg else None)

    plant = PlantNode(load_vessel(info, context(sea)), PlantRun(lockstep=True, duration=10.0, controllers=(T.AUTOPILOT,)), info, GRAPH, KEY,
                      sea=sea, context=ros_context)
    assert _set(plant.node, name, value) == (True, "")
    assert _same_sea(plant._new_vessel, load_vessel(info, context({**sea, **expected})))
    assert not _same_sea(plant._new_vessel, plant.vessel)  # and it is another sea than the one in service until the next step
    plant.node.destroy_node()


@pytest.mark.ros
@pytest.mark.parametrize("name, value, key", [
    ("method", "lqr", ("method",)),
    ("actuators", ["fin"], ("actuators",)),
    ("fwlqr.rho", 0.3, ("fwlqr", "rho")),
    ("fwlqr.roll_weight.peak_frequency_rad_s", 0.5, ("fwlqr", "roll_weight", "peak_frequency_rad_s")),
    ("fwlqr.roll_weight.peak_gain", 8.0, ("fwlqr", "roll_weight", "peak_gain")),
])
def test_each_design_parameter_switches_in_exactly_that_design(ros_context, cruise_vessel, name, value, key):
    import copy

    import numpy as np

    from roll_stabilizer.node import build_design, design_for
    from ship_base.config import read_yaml, resolve

    st = _stabilizer(cruise_vessel, ros_context)
    assert _set(st.node, name, value) == (True, "")
    spin_until(None, lambda: st._designed is not None, 20, "the background redesign")
    st._switch_if_designed()  # what the next state does
    mapping = copy.deepcopy(read_yaml(resolve("bridge", "stabilizer")))
    node = mapping
    for k in key[:-1]:
        node = node[k]
    node[key[-1]] = value
    expected, _ = design_for(build_design(mapping)[1], cruise_vessel)
    got = st.core.controller
    assert got.K_x.shape == expected.K_x.shape and np.allclose(got.K_x, expected.K_x) and np.allclose(got.K_xi, expected.K_xi)
    st.node.destroy_node()
