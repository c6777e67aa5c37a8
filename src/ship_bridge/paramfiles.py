"""Parameters files checked before any process starts, as ``ros2 param set`` checks a value.

A parameters file (bringup's ``--params FILE``, a scenario's ``parameters:``) is what ``ros2 param
dump /node`` writes: node blocks (``/autopilot``, ``plant``, the wildcards ``/*`` and ``/**``), each
with ``ros__parameters`` whose nested keys are dotted names. rclpy gives a node every block whose
name matches it, drops a key the node does not declare without a word, and takes
``use_sim_time: true`` before any callback of the node could refuse it. So bringup checks the
files against the run's nodes first (:func:`check_files`):

- ``use_sim_time`` other than false is refused: the nodes' time is the plant's stamps;
- a key that no node of its block declares is refused;
- a value goes through the node's own loader (:class:`ship_msgs.params.ParamSet`), on its own,
  then with every other value the files give that node, in rclpy's order;
- a block naming a node the run does not have is refused (``/**`` is every node's);
- what a node only reports (``graph_id``, ``vessel``, its read-only settings) is ignored, as the
  node ignores it.

The nodes still check what they are given: this is the first line of defence, not the only one.
No ROS here: the parameter lists come from the node modules, which import ROS only when a node is built.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence

from ship_base.config import ConfigError, read_yaml, resolve
from ship_msgs import params as P
from ship_msgs import topics as T

SIM_TIME = "use_sim_time"
#: rclpy's own parameters a dump holds besides ``use_sim_time``; no node of ours reads them.
RCLPY_OWN = ("start_type_description_service",)
#: Why ``use_sim_time: true`` is refused from a file (``false``, which every ``ros2 param dump`` writes, is what the nodes do).
SIM_TIME_WHY = "the nodes' time is the plant's stamps on /ship/state, not /clock"


@dataclass(frozen=True)
class NodeParameters:
    """What a parameters file may set on one node, and how the node checks it.

    Attributes
    ----------
    name : str
        The node's name (``autopilot``), in the root namespace.
    params : tuple of Param
        Its run-time parameters (read-only ones are only reported).
    mapping : dict
        The raw mapping the node starts from in this run (its files' keys).
    build : callable
        ``mapping -> configuration``, the node's loader; raises ``ConfigError`` with the reason.
    info : tuple of str
        Parameters it only reports (``graph_id``): a file's are ignored.
    """

    name: str
    params: tuple[P.Param, ...]
    mapping: dict
    build: Callable[[dict], Any]
    info: tuple[str, ...] = ()

    @property
    def settable(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params if not p.read_only)

    def declares(self, key: str) -> bool:
        """A parameter of this node: settable, or only reported (then ignored from a file)."""
        return key in self.info or key in RCLPY_OWN or any(p.name == key for p in self.params)

    def refusal(self, values: Mapping[str, Any]) -> Optional[str]:
        """Why the node refuses ``{name: value}`` at its start (None: taken); only-reported names are ignored."""
        ours = {k: v for k, v in values.items() if k in self.settable}
        if not ours:
            return None
        return P.ParamSet(self.params, self.mapping, self.build, lambda _: None).change(ours)


@dataclass(frozen=True)
class Block:
    """One node block of a parameters file: ``name`` as written, its values by dotted name."""

    path: Path
    name: str
    values: dict[str, Any]

    @property
    def wildcard(self) -> bool:
        return "*" in self.name


def _dotted(tree: Mapping, prefix: str = "") -> dict[str, Any]:
    """Nested YAML as rclpy reads it: ``{gains: {kp: 2}}`` is ``gains.kp``."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(_dotted(value, f"{name}."))
        else:
            out[name] = value
    return out


def read_blocks(path: str | Path) -> list[Block]:
    """The node blocks of a parameters file, in the file's order.

    Raises
    ------
    ConfigError
        Not YAML, or not ``<node>: {ros__parameters: {...}}`` entries.
    """
    from ship_sim.scenario import check_parameters_file

    path = Path(path)
    return [Block(path, str(name), _dotted(body["ros__parameters"])) for name, body in check_parameters_file(path).items()]


def matches(pattern: str, node: str) -> bool:
    """Whether a block name applies to node ``node`` (root namespace), as rcl matches them.

    ``*`` stands for one name, ``**`` for any number; a name without its leading slash is in the
    root namespace (``plant`` is ``/plant``).
    """

    def match(want: list[str], have: list[str]) -> bool:
        if not want:
            return not have
        if want[0] == "**":
            return any(match(want[1:], have[i:]) for i in range(len(have) + 1))
        return bool(have) and want[0] in ("*", have[0]) and match(want[1:], have[1:])

    return match([t for t in pattern.split("/") if t], [t for t in node.split("/") if t])


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _refused(where: str, key: str, value: Any, reason: str) -> ConfigError:
    """One line naming where, the key, the value and what was expected (the loader's reason, if it says them)."""
    if key in reason and _show(value) in reason:
        return ConfigError(f"{where}: {reason}")
    return ConfigError(f"{where}: {key}: {reason} (found {_show(value)})")


def check_files(paths: Sequence[str | Path], nodes: Mapping[str, NodeParameters]) -> None:
    """Check parameters files against the run's nodes, before any of them starts.

    Parameters
    ----------
    paths : sequence of path
        The files in the order the nodes get them (``--params-file`` each).
    nodes : mapping
        The run's nodes that read parameters files, by name (:func:`run_nodes`).

    Raises
    ------
    ConfigError
        One line naming the file, the node, the key, the value and what was expected.
    """
    blocks = [b for path in paths for b in read_blocks(path)]
    for b in blocks:
        targets = [n for n in nodes.values() if matches(b.name, n.name)]
        if not targets:
            keys = ", ".join(sorted(b.values)) or "none"
            raise ConfigError(f"{b.path}: {b.name}: no node of this run takes parameters by this name (keys {keys}); "
                              f"expected one of {', '.join('/' + n for n in nodes)}, or /** for all of them")
        for key, value in b.values.items():
            where = f"{b.path}: {b.name}"
            if key == SIM_TIME:
                if value is not False:
                    raise ConfigError(f"{where}: {SIM_TIME}: expected false (or no such line), found {_show(value)}: {SIM_TIME_WHY}")
                continue
            holders = [n for n in targets if n.declares(key)]
            if not holders:
                known = sorted({name for n in targets for name in n.settable})
                whose = f"the {targets[0].name}'s" if len(targets) == 1 else "those of " + ", ".join(n.name for n in targets)
                raise ConfigError(f"{where}: unknown parameter {key!r} (found {_show(value)}); expected {whose}: {', '.join(known)}")
            for n in holders:
                reason = n.refusal({key: value})
                if reason:
                    raise _refused(f"{where} ({n.name})" if b.wildcard else where, key, value, reason)
    _check_together(blocks, nodes)


def node_values(blocks: Sequence[Block], node: str) -> dict[str, Any]:
    """The values the blocks give node ``node``, as rclpy merges them.

    Measured with rclpy (Jazzy): blocks of the same name merge, a later file's value winning; a node
    then takes the blocks that match it in the order their names first appear, a later block
    winning (``plant`` and ``/plant`` are two blocks).
    """
    merged: dict[str, dict[str, Any]] = {}
    for b in blocks:
        merged.setdefault(b.name, {}).update(b.values)
    values: dict[str, Any] = {}
    for name, block_values in merged.items():
        if matches(name, node):
            values.update(block_values)
    return values


def _check_together(blocks: Sequence[Block], nodes: Mapping[str, NodeParameters]) -> None:
    """Each node's values from all the files at once, for the checks across settings."""
    for n in nodes.values():
        reason = n.refusal(node_values(blocks, n.name))
        if reason:
            files = ", ".join(dict.fromkeys(str(b.path) for b in blocks if matches(b.name, n.name)))
            raise ConfigError(f"{files}: /{n.name}: {reason} (the files' values together)")


def run_nodes(scenario, mapping: Mapping[str, Any], info) -> dict[str, NodeParameters]:
    """The nodes of a run that read its parameters files (the plant and the controllers), each as it starts.

    Parameters
    ----------
    scenario : ship_sim.scenario.Scenario
    mapping : mapping
        The scenario's raw mapping (what the run file holds: the plant's sea is read from it).
    info : ship_sim.vessel.VesselInfo
    """
    from ship_sim import plant_params as plant

    out = {T.PLANT: NodeParameters(T.PLANT, plant.sea_params(info), plant.sea_mapping(info, dict(mapping)), plant.context_from,
                                   plant.INFO_PARAMS)}
    for role in scenario.controllers:
        out[role] = CONTROLLER_PARAMETERS[role](scenario)
    return out


def _autopilot(scenario) -> NodeParameters:
    from ship_autopilot import node
    from ship_autopilot.setup import settings_from, settings_mapping

    return NodeParameters(T.AUTOPILOT, node.PARAMS, settings_mapping(scenario.gains, scenario.autopilot), settings_from, node.INFO_PARAMS)


def _stabilizer(scenario) -> NodeParameters:
    from roll_stabilizer import node

    design = read_yaml(resolve(scenario.stabilizer, "stabilizer"))
    return NodeParameters(T.STABILIZER, node.PARAMS, {**design, "enabled": True}, node.build_design, node.INFO_PARAMS)


#: How each controller of the contract (:data:`ship_msgs.topics.CONTROLLERS`) takes a parameters file.
CONTROLLER_PARAMETERS: dict[str, Callable[[Any], NodeParameters]] = {T.AUTOPILOT: _autopilot, T.STABILIZER: _stabilizer}
