"""The layers point one way: ship_base <- {ship_msgs, ship_nmea} <- ship_runtime <- ship_sim <- ship_sensors <-
{ship_autopilot, roll_stabilizer} <- ship_bridge.

Every import of every module under ``src/`` is read from its syntax tree, lazy imports inside
functions included, and so is every string that names a module under ``src/`` (``python -m``,
``importlib``): an import the syntax tree would not show. An arrow to a package of the same or a
higher layer fails, and so does ROS in a domain package's core (only its ``node.py`` talks to ROS).
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

#: Layer of each package; a module may import packages of lower layers only (and its own package).
#: (ship_sensors between the plant and the controllers: its node reads the plant's vessel and run file; the autopilot uses its wave filter.)
LAYERS = {"ship_base": 0, "ship_msgs": 1, "ship_nmea": 1, "ship_runtime": 2, "ship_sim": 3, "ship_sensors": 3.5, "ship_autopilot": 4,
          "roll_stabilizer": 4, "ship_bridge": 5}
#: What only a node (or the application) may import: ROS itself, its message packages, and ship_msgs' ROS side.
ROS = ("rclpy", "rosidl", "builtin_interfaces", "std_msgs", "sensor_msgs", "rosgraph_msgs", "diagnostic_msgs", "nav_msgs",
       "geometry_msgs", "rcl_interfaces", "ship_msgs.convert", "ship_msgs.rosenv", "ship_msgs.cdr", "ship_msgs.navigation", "ship_msgs.routes", "ship_runtime")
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


def _module_strings(path: Path, src: Path) -> list[tuple[int, str]]:
    """``(line, module)`` of every string in a file that is the dotted name of a module under ``src``."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and re.fullmatch(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)+", node.value):
            where = src.joinpath(*node.value.split("."))
            if where.with_suffix(".py").is_file() or (where / "__init__.py").is_file():
                out.append((node.lineno, node.value))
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
    for line, module in _module_strings(path, src):
        top = module.split(".")[0]
        if top in LAYERS and top != own and LAYERS[top] >= LAYERS[own]:
            problems.setdefault((line, "name"), f"line {line}: {own} (layer {LAYERS[own]}) names the module {module} (layer "
                                                f"{LAYERS[top]}) in a string, an import pointing up")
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


def test_the_check_sees_module_names_in_strings(tmp_path):
    """A module named in a string (``python -m``) is an import too: the contract naming a node fails, as it once did."""
    for name in ("ship_sim/node.py", "ship_msgs/topics.py", "ship_bridge/supervisor.py"):
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_text("")
    (tmp_path / "ship_msgs" / "topics.py").write_text('NODES = {"plant": "ship_sim.node"}\nFILE = "ship_sim.png"\n')
    (tmp_path / "ship_bridge" / "supervisor.py").write_text('CMD = ["-m", "ship_sim.node"]\n')  # downwards: the application's
    problems = _problems(tmp_path / "ship_msgs" / "topics.py", tmp_path)
    assert len(problems) == 1 and "names the module ship_sim.node (layer 3) in a string" in problems[0], problems
    assert _problems(tmp_path / "ship_bridge" / "supervisor.py", tmp_path) == []


def test_every_role_runs_a_node_module_the_application_imports():
    """The graph's roles and their nodes: the contract declares the roles, bringup's supervisor imports each node."""
    from ship_bridge.supervisor import NODE_MODULES
    from ship_msgs import topics as T

    assert set(NODE_MODULES) == {T.PLANT, T.RECORDER, T.NMEA, T.SENSORS, *T.CONTROLLERS}
    assert all(callable(m.main) and m.__spec__.origin.endswith(".py") for m in NODE_MODULES.values())


def _cycle(src: Path) -> list[str]:
    """A cycle of imports among the modules under ``src`` (a module and its own package aside), or []."""
    modules = {".".join(p.relative_to(src).with_suffix("").parts).removesuffix(".__init__"): p for p in src.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        graph[name] = set()
        for _, module in _imports(path, src):
            while module and module not in modules:  # `from pkg.mod import name`: the module, not the name
                module = module.rpartition(".")[0]
            if module and module != name and not name.startswith(module + "."):
                graph[name].add(module)
    done: set[str] = set()

    def visit(name: str, path: list[str]) -> list[str]:
        for dep in sorted(graph[name]):
            if dep in path:
                return path[path.index(dep):] + [dep]
            if dep not in done:
                found = visit(dep, path + [dep])
                if found:
                    return found
        done.add(name)
        return []

    for name in sorted(graph):
        found = [] if name in done else visit(name, [name])
        if found:
            return found
    return []


def test_no_module_imports_itself_round_a_circle():
    """Two modules that import each other (once the campaign's engines and grid) are one room split in two."""
    assert _cycle(SRC) == [], " -> ".join(_cycle(SRC))


def test_the_circle_check_finds_one(tmp_path):
    (tmp_path / "ship_bridge").mkdir()
    (tmp_path / "ship_bridge" / "a.py").write_text("def f():\n    from ship_bridge.b import g\n")
    (tmp_path / "ship_bridge" / "b.py").write_text("from ship_bridge import a\n")
    assert _cycle(tmp_path) in (["ship_bridge.a", "ship_bridge.b", "ship_bridge.a"], ["ship_bridge.b", "ship_bridge.a", "ship_bridge.b"])


def test_the_campaigns_fast_engine_imports_no_node():
    """The ROS-free engine builds the cores with their factories (``load_autopilot``, ``build_core``), not from the nodes."""
    from ship_bridge.supervisor import NODE_MODULES

    nodes = {m.__name__ for m in NODE_MODULES.values()}
    imported = {m for _, m in _imports(SRC / "ship_bridge" / "campaign" / "engines.py", SRC)}
    assert not {m for m in imported if any(m == n or m.startswith(n + ".") for n in nodes)}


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
