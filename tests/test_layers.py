"""The layers point one way: ship_base <- {ship_msgs, ship_nmea} <- {ship_sim, ship_sensors} <- {ship_autopilot, roll_stabilizer} <- ship_bridge.

Every import of every module under ``src/`` is read from its syntax tree, lazy imports inside
functions included. An arrow to a package of the same or a higher layer fails, and so does ROS in
a domain package's core (only its ``node.py`` talks to ROS).
"""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

#: Layer of each package; a module may import packages of lower layers only (and its own package).
LAYERS = {"ship_base": 0, "ship_msgs": 1, "ship_nmea": 1, "ship_sim": 2, "ship_sensors": 2, "ship_autopilot": 3, "roll_stabilizer": 3,
          "ship_bridge": 4}
#: What only a node (or the application) may import: ROS itself, its message packages, and ship_msgs' ROS side.
ROS = ("rclpy", "rosidl", "builtin_interfaces", "std_msgs", "sensor_msgs", "rosgraph_msgs", "diagnostic_msgs", "nav_msgs",
       "geometry_msgs", "rcl_interfaces", "ship_msgs.convert", "ship_msgs.rosenv", "ship_msgs.cdr")
DOMAIN = ("ship_sim", "ship_sensors", "ship_autopilot", "roll_stabilizer")
#: Packages with no node at all: ROS in any of their modules fails.
ROS_FREE = ("ship_base", "ship_nmea")


def _imports(path: Path, src: Path) -> list[tuple[int, str]]:
    """``(line, module)`` of every import in a file, relative imports resolved."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = ".".join(path.relative_to(src).with_suffix("").parts[:-1])
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            out.append((node.lineno, module))
            out += [(node.lineno, f"{module}.{alias.name}") for alias in node.names]  # `from ship_msgs import convert`
    return out


def _modules():
    return sorted(p for p in SRC.rglob("*.py"))


def test_every_package_is_in_a_layer_and_in_the_wheel():
    packages = {p.parent.relative_to(SRC).as_posix().replace("/", ".") for p in SRC.rglob("__init__.py")}
    assert {p.split(".")[0] for p in packages} == set(LAYERS)
    listed = set(tomllib.loads((SRC.parent / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    assert packages | {"ship_config"} == listed


def _problems(path: Path, src: Path = SRC) -> list[str]:
    own = path.relative_to(src).parts[0]
    problems: dict[tuple[int, str], str] = {}  # one per import statement and kind
    for line, module in _imports(path, src):
        top = module.split(".")[0]
        if top in LAYERS and top != own and LAYERS[top] >= LAYERS[own]:
            problems.setdefault((line, "up"), f"line {line}: {own} (layer {LAYERS[own]}) imports {module} (layer {LAYERS[top]})")
        ros = any(module == r or module.startswith(r + ".") for r in ROS)
        if ros and (own in ROS_FREE or (own in DOMAIN and path.name != "node.py")):
            problems.setdefault((line, "ros"), f"line {line}: {path.relative_to(src)} is ROS-free but imports {module}")
    return list(problems.values())


@pytest.mark.parametrize("path", _modules(), ids=lambda p: p.relative_to(SRC).as_posix())
def test_no_import_points_up(path: Path):
    problems = _problems(path)
    assert not problems, "\n".join(problems)


def test_the_check_sees_lazy_upward_imports(tmp_path):
    """A test that cannot fail is a defect: upward and ROS imports inside a function are found."""
    bad = tmp_path / "ship_sim" / "x.py"
    bad.parent.mkdir()
    bad.write_text("def f():\n    from ship_bridge.bag import load_log\n    from ship_msgs import convert\n    from . import lockstep\n")
    problems = _problems(bad, tmp_path)
    assert len(problems) == 2 and "imports ship_bridge.bag" in problems[0] and "ship_msgs.convert" in problems[1]


@pytest.mark.graph
def test_the_ore_carrier_plant_loads_no_cruise_hydrodynamics():
    code = textwrap.dedent("""
        import sys
        import ship_sim.node
        heavy = [m for m in sys.modules if m.startswith(("ship_sim.cruise.hydro", "ship_sim.cruise.model", "ship_sim.cruise.memory",
                                                           "ship_sim.cruise.waves", "scipy"))]
        print(heavy)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


@pytest.mark.graph
def test_the_autopilot_reads_the_cruise_ship_without_building_it():
    code = textwrap.dedent("""
        import sys
        import ship_autopilot.node
        from ship_sim.vessel import vessel_info
        info = vessel_info("cruise_ship", 23.0)
        print(info.steering_joint, round(info.steering_limit, 6), "ship_sim.cruise.model" in sys.modules, "scipy" in sys.modules)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["pod", "0.610865", "False", "False"]


def test_the_nmea_core_may_not_import_ros_anywhere(tmp_path):
    """ship_nmea has no node: ROS in any of its modules is found, node.py included."""
    bad = tmp_path / "ship_nmea" / "node.py"
    bad.parent.mkdir()
    bad.write_text("import rclpy\nfrom ship_sim.route import Route\n")
    problems = _problems(bad, tmp_path)
    assert len(problems) == 2 and "ROS-free but imports rclpy" in problems[0] and "imports ship_sim.route" in problems[1]
