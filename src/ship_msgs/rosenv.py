"""The environment the ROS 2 pip wheels need, set by the project rather than by the user; publisher,
subscription and spin helpers every node uses.

Measured on these machines (``shared/notes/ros2-pip-wheels.md``): ``ament_index_python`` needs
``AMENT_PREFIX_PATH`` (the venv does not set it), ``rclpy.init`` needs a writable log directory,
and discovery should stay on this host unless the user says otherwise.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any, Callable

#: Where run directories go unless told otherwise (relative to the working directory, like ``ros2 bag record``).
DEFAULT_LOG_DIR = Path("logs")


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
    return env


def spin(executor, done=lambda: False, period: float = 0.05) -> str | None:
    """Spin ``executor`` until ``done()`` or SIGINT/SIGTERM; return the signal's name, if any.

    rclpy's EventsExecutor does not wake up on SIGINT by itself (measured here: ``spin()`` ignores
    it), so the process's own handlers set a flag that the loop checks every ``period`` seconds.
    Call after ``rclpy.init`` (which installs rclpy's handlers; these replace them).
    """
    import signal

    caught: list[str] = []

    def handler(signum, frame):
        caught.append(signal.Signals(signum).name)

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        while not caught and not done():
            executor.spin_once(timeout_sec=period)
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    return caught[0] if caught else None


class CpuMeter:
    """CPU time a node spends between its first and its last handled messages (the run, not the imports).

    ``tick()`` on every handled message; :meth:`summary` gives the count and the CPU microseconds
    per message, which ``scripts/bench_graph.py`` prints per process. The process clock is read on
    the first tick and every ``every`` ticks after it: reading it is a system call that costs more
    than the work being measured.
    """

    def __init__(self, every: int = 256) -> None:
        import time

        self._clock = time.process_time
        self.every = every
        self.count = 0
        self.first: float | None = None
        self.last = 0.0
        self.counted = 0  # messages between the first and the last clock reading

    def tick(self) -> None:
        self.count += 1
        if self.count % self.every == 1 or self.every == 1:
            now = self._clock()
            if self.first is None:
                self.first = now
            self.last = now
            self.counted = self.count - 1

    def summary(self) -> dict[str, Any]:
        import resource

        cpu = (self.last - self.first) if self.first is not None else 0.0
        usage = resource.getrusage(resource.RUSAGE_SELF)
        return {"messages": self.count, "cpu_run_s": cpu, "cpu_us_per_message": cpu / self.counted * 1e6 if self.counted else None,
                "cpu_total_s": usage.ru_utime + usage.ru_stime, "max_rss_kib": usage.ru_maxrss}


def run_node(make, ros_args: list[str] | None = None, done_attr: str | None = None, stats: Path | None = None):
    """Run one node process: ``rclpy.init``, build the wrapper with ``make()``, spin, shut down.

    ``make`` returns an object with a ``.node`` (an rclpy Node); with ``done_attr`` the spin ends
    when that attribute of the object becomes true (the plant's end of run). With ``stats`` the
    wrapper's ``stats()`` (a dict) is written there as JSON at exit. Returns the wrapper (for the
    caller's summary), also after SIGINT/SIGTERM.
    """
    import json

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor

    rclpy.init(args=["--ros-args", *ros_args] if ros_args else None)
    wrapper = None
    try:
        wrapper = make()
        executor = EventsExecutor()
        executor.add_node(wrapper.node)
        spin(executor, done=(lambda: getattr(wrapper, done_attr)) if done_attr else (lambda: False))
    except ExternalShutdownException:
        pass
    finally:
        rclpy.try_shutdown()
        if stats is not None and wrapper is not None and hasattr(wrapper, "stats"):
            stats.write_text(json.dumps(wrapper.stats(), indent=2))
    return wrapper


def publisher(node, topic) -> Any:
    """A publisher of contract ``topic`` (a :class:`ship_msgs.topics.Topic`) with its offered QoS."""
    return node.create_publisher(topic.msg_class, topic.name, topic.qos.to_rclpy())


def subscribe(node, topic, callback: Callable, raw: bool = False, qos: Any = None) -> Any:
    """A subscription to contract ``topic`` with the nodes' QoS (volatile; latched topics transient-local)."""
    return node.create_subscription(topic.msg_class, topic.name, callback, qos or topic.qos.subscriber(), raw=raw)
