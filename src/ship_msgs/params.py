"""Run-time parameters: a node's configuration as standard ROS 2 parameters, checked by the same loader as the files.

Each node names the settings a user may change while the ship sails (:class:`Param`). The
parameter names are the keys of the configuration files (``gains.kp``, ``turn_rate.max_rate_deg_min``,
``sea.significant_height_m``), units in the name as in the files, so ``ros2 param dump /autopilot``
is a file a scenario can load (``parameters:``, handed to every node as ``--params-file``), and
``ros2 param describe`` says what each one means. A change is merged into the node's raw YAML
mapping and loaded into the configuration dataclass; a value the loader refuses is refused with
its message, which ``ros2 param set`` prints after "Setting parameter failed:". Numbers take
integers as well as floats (``ros2 param set /autopilot gains.kp 15``) and stay doubles (``ros2 param
describe`` and ``ros2 param dump`` say ``15.0``). Every change is on
``/parameter_events``, which the recorder logs.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

from ship_base.config import ConfigError, bounds


@dataclass(frozen=True)
class Param:
    """One run-time parameter.

    Attributes
    ----------
    name : str
        ROS parameter name, dotted (``gains.kp``); also the path in the node's YAML mapping.
    description : str
        What it is, in what unit.
    kind : type
        ``float``, ``int``, ``bool``, ``str`` or ``list`` (of str).
    read_only : bool
        Shown, but a change makes no sense while the ship sails.
    within : type, optional
        The configuration dataclass whose field (YAML key: the name's last part) the value goes
        into: its bounds become the descriptor's range and are added to the description.
    """

    name: str
    description: str
    kind: type = float
    read_only: bool = False
    within: Optional[type] = None

    @property
    def path(self) -> tuple[str, ...]:
        return tuple(self.name.split("."))

    def get(self, mapping: dict) -> Any:
        node: Any = mapping
        for key in self.path:
            if not isinstance(node, dict) or key not in node:
                return None
            node = node[key]
        return node

    def set(self, mapping: dict, value: Any) -> None:
        node = mapping
        for key in self.path[:-1]:
            if not isinstance(node.get(key), dict):
                node[key] = {}  # a section the file left out (or null)
            node = node[key]
        node[self.path[-1]] = value


def _checked(param: Param, value: Any) -> Any:
    """The value in the parameter's kind, or ConfigError naming what was expected."""
    if param.kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{param.name}: expected a number, found {value!r}")
        return float(value)
    if param.kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{param.name}: expected an integer, found {value!r}")
        return value
    if param.kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{param.name}: expected true or false, found {value!r}")
        return value
    if param.kind is list:
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise ConfigError(f"{param.name}: expected a list of names, found {value!r}")
        return list(value)
    if not isinstance(value, str):
        raise ConfigError(f"{param.name}: expected a string, found {value!r}")
    return value


@dataclass
class ParamSet:
    """A node's run-time parameters over its raw configuration mapping.

    Parameters
    ----------
    params : tuple of Param
    mapping : dict
        The raw YAML mapping the configuration was loaded from (kept exact: no unit round trip).
    build : callable
        ``mapping -> configuration``; raises ``ConfigError`` (a ``ValueError``) with the reason.
    apply : callable
        ``configuration -> None``: puts a new configuration into service (called only when
        ``build`` succeeded).
    clock : callable, optional
        ``() -> float``: the node's sim time [s] (the stamp of its latest state), to stamp
        :attr:`changes` with.

    Attributes
    ----------
    changes : list of dict
        Every change put into service: ``{"t_s": sim time, "values": {name: value}}``. The node's own
        account of when (the log's ``/parameter_events`` are stamped by the recorder, which a
        loaded host can hold back).
    """

    params: tuple[Param, ...]
    mapping: dict
    build: Callable[[dict], Any]
    apply: Callable[[Any], None]
    clock: Optional[Callable[[], float]] = None
    by_name: dict[str, Param] = field(init=False)
    changes: list = field(init=False, default_factory=list)

    def __post_init__(self) -> None:
        self.by_name = {p.name: p for p in self.params}

    def values(self) -> dict[str, Any]:
        """``{name: value}`` of every parameter in service, from the mapping."""
        return {p.name: p.get(self.mapping) for p in self.params}

    def change(self, values: dict[str, Any]) -> Optional[str]:
        """Apply ``{name: value}``: the reason it is refused, or None once it is in service."""
        ours = {name: value for name, value in values.items() if name in self.by_name}  # not use_sim_time, not rclpy's own
        if not ours:
            return None
        mapping = copy.deepcopy(self.mapping)
        try:
            for name, value in ours.items():
                param = self.by_name[name]
                if param.read_only:
                    raise ConfigError(f"{name} is read-only: it cannot change while the ship sails")
                param.set(mapping, _checked(param, value))
            config = self.build(mapping)
        except (ValueError, TypeError) as exc:
            return str(exc)
        self.mapping = mapping
        self.apply(config)
        self.changes.append({"t_s": self.clock() if self.clock else None, "values": ours})
        return None


def declare(node, params: ParamSet) -> None:
    """Declare ``params`` on an rclpy node (overrides from ``--params-file`` applied) and check every later change.

    Values given at start-up by a parameters file go through the same loader; a file with a bad
    value stops the node with the loader's message (the ``ConfigError`` propagates).
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.exceptions import ParameterException
    from rclpy.parameter import Parameter

    from ship_msgs.rosenv import parameter_guard

    initial = params.values()
    overrides: dict[str, Any] = {}
    for p in params.params:
        descriptor = ParameterDescriptor(description=p.description, read_only=p.read_only, dynamic_typing=True)
        if p.within is not None:
            lo, hi, text = bounds(p.within, p.path[-1])
            descriptor.additional_constraints = text
            if lo is not None and hi is not None and p.kind is float:
                descriptor.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
            elif lo is not None and hi is not None and p.kind is int:
                descriptor.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        default = initial[p.name]
        if default is None:
            default = {float: 0.0, int: 0, bool: False, str: "", list: []}[p.kind]
        try:
            value = node.declare_parameter(p.name, default, descriptor, ignore_override=p.read_only).value
        except ParameterException as exc:  # a parameters file's value outside the descriptor's range
            raise ConfigError(f"parameters file: {exc}") from None
        if p.kind is float and isinstance(value, int) and not isinstance(value, bool):  # a file's `30` for 30.0
            value = float(value)
            node.set_parameters([Parameter(p.name, Parameter.Type.DOUBLE, value)])
        if value != default and not p.read_only:
            overrides[p.name] = value  # from a parameters file
    if overrides:
        reason = params.change(overrides)
        if reason:
            raise ConfigError(f"parameters file: {reason}")

    floats = {p.name for p in params.params if p.kind is float}

    def as_declared(changes: list) -> list:
        # ros2 param set sends "30" as an integer: a number parameter stays a double (describe, dump)
        return [Parameter(c.name, Parameter.Type.DOUBLE, float(c.value)) if c.name in floats and c.type_ is Parameter.Type.INTEGER else c
                for c in changes]

    node.add_pre_set_parameters_callback(as_declared)
    node.add_on_set_parameters_callback(parameter_guard(lambda changes: params.change({c.name: c.value for c in changes})))


def declare_info(node, name: str, value: Any, description: str) -> None:
    """A read-only parameter that only says what the node is (vessel, graph, mode).

    A parameters file does not override it: a ``ros2 param dump`` of another run (another graph's
    identity) loaded into this one must not make the node misreport itself.
    """
    from rcl_interfaces.msg import ParameterDescriptor

    node.declare_parameter(name, value, ParameterDescriptor(description=description, read_only=True), ignore_override=True)
