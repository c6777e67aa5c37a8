"""The README is part of the contract: every topic, its type, and the commands it tells users to type."""

from __future__ import annotations

import re
from pathlib import Path

from ship_msgs import topics as T

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_every_contract_topic_is_in_the_readme_table_with_its_type():
    rows = {m.group(1): m.group(2) for m in re.finditer(r"^\| `(/[\w/]+)` \| `(\w+/msg/\w+)` \|", README, re.M)}
    assert rows == {t.name: t.type_name for t in T.TOPICS}


def test_readme_pub_line_uses_the_contract_and_the_command_lines_default_wait():
    line = next(l for l in README.splitlines() if l.startswith("ros2 topic pub"))  # noqa: E741
    assert f"{T.COURSE_SETPOINT.name} {T.COURSE_SETPOINT.type_name}" in line
    assert "--once" in line and " -w" not in line  # one matching subscriber is enough: no order is lost (tests/test_live.py)


def _code_parameters() -> set[tuple[str, str]]:
    from roll_stabilizer.node import PARAMS as STABILIZER
    from ship_autopilot.node import PARAMS as AUTOPILOT
    from ship_sim.plant_params import sea_params
    from ship_sim.vessel import vessel_info

    plant = {p for v in ("cruise_ship", "ore_carrier") for p in sea_params(vessel_info(v))}
    return {(node, p.name) for node, ps in ((T.AUTOPILOT, AUTOPILOT), (T.STABILIZER, STABILIZER), (T.PLANT, plant))
            for p in ps if not p.read_only}


def test_the_readme_parameter_table_is_every_settable_parameter():
    rows = set()
    for m in re.finditer(r"^\| `/(\w+)` \| ((?:`[\w.]+`(?:, )?)+) \|", README, re.M):
        rows |= {(m.group(1), name) for name in re.findall(r"`([\w.]+)`", m.group(2))}
    assert rows == _code_parameters()


def test_every_ros2_param_line_names_a_parameter_of_that_node():
    settable = _code_parameters()
    lines = [l.split() for l in README.splitlines() if l.startswith("ros2 param set ") or l.startswith("ros2 param describe ")]  # noqa: E741
    assert len(lines) >= 4
    for words in lines:
        assert (words[3].lstrip("/"), words[4]) in settable, " ".join(words)
