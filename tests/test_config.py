"""Configuration loading: every bad file gives one clear error naming the field, value and expectation."""

from __future__ import annotations

import math

import pytest

from ship_base.config import ConfigError, load, load_file
from ship_sim.scenario import load_scenario
from ship_sim.ore_carrier import OreCarrierParams, SteeringGear
from ship_sim.vessel import read_vessel_file, load_vessel
from scenario_files import write_scenario

GOOD_GEAR = {"time_constant_s": 2.5, "rate_limit_deg_s": 3.0, "backlash_deg": 1.0, "angle_limit_deg": 35.0}


def test_degrees_become_radians_at_load():
    gear = load(SteeringGear, GOOD_GEAR)
    assert gear.rate_limit == pytest.approx(math.radians(3.0))
    assert gear.angle_limit == pytest.approx(math.radians(35.0))
    assert gear.time_constant == 2.5


def test_unknown_key_is_named_with_the_expected_keys():
    with pytest.raises(ConfigError, match=r"gear: unknown key 'time_constant'; expected keys: angle_limit_deg, backlash_deg"):
        load(SteeringGear, {**GOOD_GEAR, "time_constant": 1.0}, "gear")


def test_negative_time_constant_names_field_value_and_expectation():
    with pytest.raises(ConfigError, match=r"gear\.time_constant_s: expected a positive time constant in s \(> 0\), found -2\.5"):
        load(SteeringGear, {**GOOD_GEAR, "time_constant_s": -2.5}, "gear")


@pytest.mark.parametrize("value", ["2.5", True, None, [2.5]])
def test_wrong_type(value):
    with pytest.raises(ConfigError, match=r"gear\.time_constant_s: expected a positive time constant in s \(> 0\), found"):
        load(SteeringGear, {**GOOD_GEAR, "time_constant_s": value}, "gear")


def test_missing_key():
    data = dict(GOOD_GEAR)
    del data["backlash_deg"]
    with pytest.raises(ConfigError, match=r"gear\.backlash_deg: missing"):
        load(SteeringGear, data, "gear")


def test_nan_is_rejected():
    with pytest.raises(ConfigError, match="found nan"):
        load(SteeringGear, {**GOOD_GEAR, "angle_limit_deg": float("nan")}, "gear")


def test_cross_field_check_on_nomoto_time_constants(tmp_path):
    _, _, _, data = read_vessel_file("ore_carrier")
    data["nomoto"]["T2"] = 10.0
    with pytest.raises(ConfigError, match="expected T2 < T1"):
        load(OreCarrierParams, data, "v")


def test_missing_file_and_bad_yaml(tmp_path):
    with pytest.raises(ConfigError, match="no such configuration file"):
        load_file(SteeringGear, tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_file(SteeringGear, bad)


def test_unknown_vessel_lists_known_ones(tmp_path):
    with pytest.raises(ConfigError, match=r"unknown vessel 'titanic'; expected one of: .*ore_carrier"):
        load_vessel("titanic")
    scenario = write_scenario(tmp_path, {"vessel": "titanic", "duration_s": 10}, "s")
    with pytest.raises(ConfigError, match=r"unknown vessel 'titanic'"):
        load_scenario(scenario)


def test_unknown_vessel_model(tmp_path):
    f = tmp_path / "v.yaml"
    f.write_text("model: warp_drive\n")
    with pytest.raises(ConfigError, match=r"unknown vessel model 'warp_drive'; expected one of: .*nomoto_ore_carrier"):
        load_vessel(f)


def test_scenario_checks(tmp_path):
    f = write_scenario(tmp_path, {"vessel": "ore_carrier", "duration_s": 10,
                                  "setpoints": [{"time_s": 5, "course_deg": 1}, {"time_s": 1, "course_deg": 2}]}, "s")
    with pytest.raises(ConfigError, match="expected increasing time_s"):
        load_scenario(f)
    write_scenario(tmp_path, {"vessel": "ore_carrier", "duration_s": 10, "controllers": ["autopilot", "helmsman"]}, "s")
    with pytest.raises(ConfigError, match=r"controllers\[1\]: expected one of 'autopilot', 'stabilizer', found 'helmsman'"):
        load_scenario(f)
    write_scenario(tmp_path, {"vessel": "ore_carrier", "duration_s": -1}, "s")
    with pytest.raises(ConfigError, match=r"s\.yaml: duration_s: expected a positive duration in s \(> 0 and <= 1e\+07\), found -1"):
        load_scenario(f)


def test_shipped_scenarios_load_and_seed_override():
    s = load_scenario("course_change_30", seed=42)
    assert s.seed == 42 and s.vessel == "ore_carrier"
    assert s.setpoints[0].course == pytest.approx(math.radians(30.0))
    load_scenario("course_sequence")
