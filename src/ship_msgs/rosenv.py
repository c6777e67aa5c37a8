"""The environment the ROS 2 pip wheels need, set by the project rather than by the user; the run's key as bringup
hands it down; publishers, subscriptions, the parameter guard and the graph watch on the contract's topics.

A node process's life (bringup's gate, spinning, shutting down, the CPU meter) is :mod:`ship_runtime`'s.

Measured on these machines (``shared/notes/ros2-pip-wheels.md``): ``ament_index_python`` needs
``AMENT_PREFIX_PATH`` (the venv does not set it), ``rclpy.init`` needs a writable log directory,
and discovery should stay on this host unless the user says otherwise.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any, Callable, Sequence

#: Where run directories go unless told otherwise (relative to the working directory, like ``ros2 bag record``).
DEFAULT_LOG_DIR = Path("logs")

#: The project's Fast DDS profile: the writers' heartbeat period (the file says why).
DDS_PROFILE = Path(__file__).with_name("fastdds_profile.xml")
#: The variables Fast DDS reads a profile file from (2.x: the first; the second is the newer name, for a user's own).
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


#: ROS domains whose DDS ports stay below Linux's ephemeral port range (32768-60999): 0-101. In a higher domain
#: a participant's port can be taken by some other socket, and then it is not discovered (measured here: a
#: second graph and a restarted node went unseen in domain 123).
SAFE_DOMAINS = range(0, 102)


def private_domain(salt: int) -> int:
    """A ROS domain for a batch of runs of our own (tests, reproductions), among the safe ones and never 0."""
    return 1 + salt % (SAFE_DOMAINS.stop - 1)


def configure(environ: dict[str, str] | None = None) -> dict[str, str]:
    """Fill in the variables rclpy and ament need, without overriding what the user set.

    Must run before ``rclpy.init``. Returns the environment it modified (``os.environ`` by default),
    so bringup can hand the same environment to its children.

    Parameters
    ----------
    environ : dict, optional
        Environment to modify in place; ``os.environ`` if omitted.
    """
    env = os.environ if environ is None else environ
    prefix = sys.prefix
    if prefix not in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        env["AMENT_PREFIX_PATH"] = os.pathsep.join(p for p in (prefix, env.get("AMENT_PREFIX_PATH")) if p)
    state = Path(env.get("SHIP_BRIDGE_STATE_DIR", DEFAULT_LOG_DIR.resolve() / ".ros"))
    env.setdefault("ROS_HOME", str(state))
    env.setdefault("ROS_LOG_DIR", str(state / "log"))
    Path(env["ROS_LOG_DIR"]).mkdir(parents=True, exist_ok=True)
    # Closed door by default: no traffic leaves this host unless the user widens the range.
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if not any(env.get(v) for v in PROFILE_VARIABLES):  # a profile of the user's own is theirs to tune
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(DDS_PROFILE)
    return env


def link_key(environ: dict[str, str] | None = None):
    """The run's key that bringup handed down (:mod:`ship_msgs.auth`).

    Raises
    ------
    ConfigError
        No key, or not a valid one: a node of the graph runs only under bringup.
    """
    from ship_base.config import ConfigError
    from ship_msgs.auth import KEY_ENV, InvalidKey, LinkKey

    try:
        key = LinkKey.from_env(environ)
    except InvalidKey as exc:
        raise ConfigError(str(exc)) from None
    if key is None:
        raise ConfigError(f"no {KEY_ENV} in the environment: the graph's nodes run under bringup (python scripts/bringup.py), "
                          "which hands them the run's key")
    return key


def publisher(node, topic) -> Any:
    """A publisher of contract ``topic`` (a :class:`ship_msgs.topic.Topic`) with its offered QoS."""
    return node.create_publisher(topic.msg_class, topic.name, topic.qos.to_rclpy())


def subscribe(node, topic, callback: Callable, raw: bool = False, qos: Any = None) -> Any:
    """A subscription to contract ``topic`` with the nodes' QoS (volatile; latched topics transient-local)."""
    return node.create_subscription(topic.msg_class, topic.name, callback, qos or topic.qos.subscriber(), raw=raw)


def readers_present(publisher, node, readers: Sequence[str]) -> bool:
    """Whether the nodes named ``readers`` subscribe to ``publisher``'s topic (and as many readers are matched).

    A count alone is not enough: any outside subscriber (``ros2 topic echo``, a Foxglove view)
    counts, and the first answers could go out before the recorder reads them.
    """
    if publisher.get_subscription_count() < len(readers):
        return False
    names = {info.node_name for info in node.get_subscriptions_info_by_topic(publisher.topic_name)}
    return set(readers) <= names


#: Why a node refuses ``use_sim_time: true`` (rclpy's time source would read /clock, which anyone can publish).
SIM_TIME_REFUSED = "use_sim_time stays false: this node's time is the plant's stamps on /ship/state; it reads no /clock"


def refuse_sim_time(parameters) -> str | None:
    """The reason to refuse a parameter change that turns sim time on, or None."""
    for p in parameters:
        if p.name == "use_sim_time" and p.value:
            return SIM_TIME_REFUSED
    return None


def parameter_guard(check: Callable | None = None) -> Callable:
    """An ``add_on_set_parameters_callback`` callback: sim time refused, then ``check(parameters) -> reason or None``.

    The reason is what ``ros2 param set`` prints after "Setting parameter failed:".
    """
    from rcl_interfaces.msg import SetParametersResult

    def callback(parameters):
        reason = refuse_sim_time(parameters) or (check(parameters) if check else None)
        return SetParametersResult(successful=reason is None, reason=reason or "")

    return callback


class GraphWatch:
    """Once a second (wall clock), the publishers on the graph's machine topics; outsiders and second copies alarmed.

    Parameters
    ----------
    node : rclpy.node.Node
    panel : ship_base.alarms.AlarmPanel
        The node's alarms; ``foreign_publisher`` is raised with the intruders' names and cleared
        when they are gone.
    controllers : iterable of str
        The run's controllers (who may publish commands).
    period : float
        Wall seconds between looks.
    """

    def __init__(self, node, panel, controllers, period: float = 1.0):
        from rclpy.clock import Clock, ClockType

        from ship_msgs.graph import Intruders, expected_publishers

        self.node = node
        self.panel = panel
        self.intruders = Intruders(expected_publishers(controllers))
        self.found: list = []
        self._timer = node.create_timer(period, self.look, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def look(self) -> None:
        from ship_base.alarms import AlarmName, Level

        publishers = {t: [i.node_name for i in self.node.get_publishers_info_by_topic(t)] for t in self.intruders.expected}
        self.found = self.intruders.check(publishers)
        if self.found:
            names = sorted({n for i in self.found for n in i.outsiders})
            self.panel.raise_(AlarmName.FOREIGN_PUBLISHER, "; ".join(i.describe() for i in self.found), Level.ERROR,
                              nodes=",".join(names)[:200], topics=",".join(i.topic for i in self.found))
        else:
            self.panel.clear(AlarmName.FOREIGN_PUBLISHER, "only this graph's nodes publish its machine topics")
