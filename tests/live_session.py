"""A test's own ROS client session beside a live graph (test helper)."""

from __future__ import annotations

import math
import subprocess
import sys
from contextlib import contextmanager

from ship_msgs import convert as C
from ship_msgs import topics as T
from spin import spin_until


@contextmanager
def client_context(graph):
    """A private rclpy Context for the test's client nodes while ``graph`` (a started LiveGraph) runs.

    On the way out the context is shut down (its nodes with it), and a graph still running (the test
    failed before stopping it) is killed.
    """
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        if graph.proc.poll() is None:
            graph.proc.kill()
            try:
                _, err = graph.proc.communicate(timeout=30)
            except subprocess.TimeoutExpired:  # a child still holds the pipe: say so, and leave it to its parent's death
                err = "(no words: a node still holds bringup's pipes)"
            print(f"bringup's last words (killed after a failure):\n{err[-4000:]}", file=sys.stderr)
        rclpy.try_shutdown(context=context)


#: The depth of the client's state subscription: what can queue while it does not spin.
STATE_DEPTH = 10


class Bridge:
    """The test's own ROS client of the graph: sim time from /ship/state, the announced course, parameter calls."""

    def __init__(self, context, rtf: float):
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.parameter_client import AsyncParameterClient
        from sensor_msgs.msg import JointState

        self.node = Node("bridge_user", context=context)
        self.t = 0.0
        self.rtf = rtf
        self.courses: list[float] = []
        self.states = 0  # states taken
        self.node.create_subscription(JointState, T.STATE.name, self._on_state, STATE_DEPTH)
        self.node.create_subscription(JointState, T.SET_COURSE.name, lambda m: self.courses.append(math.degrees(m.position[0]) % 360.0),
                                      T.SET_COURSE.qos.subscriber())
        self.ex = SingleThreadedExecutor(context=context)
        self.ex.add_node(self.node)
        self.clients = {n: AsyncParameterClient(self.node, n) for n in (T.AUTOPILOT, T.STABILIZER, T.PLANT)}

    def _on_state(self, m) -> None:
        self.states += 1
        if m.header.frame_id.endswith("/base_link_frd"):
            self.t = C.stamp_ns(m.header.stamp) * 1e-9

    def until(self, cond, timeout: float, what: str) -> None:
        spin_until(self.ex.spin_once, cond, timeout, what)

    def _present(self) -> float:
        """The graph's sim time now: the states queued while the test did not spin (it waited for an outside process)
        taken first. (A wait for the order's announcement came true before the queued states had moved ``t`` on, and
        a 200 s turn sailed from that stale time got 143 s.)"""
        seen = self.states
        self.until(lambda: self.states > seen + STATE_DEPTH, 10 * STATE_DEPTH / self.rtf + 10, "the queued states")
        return self.t

    def sail(self, seconds: float) -> None:
        """Wait ``seconds`` of sim time from the graph's present."""
        self.sail_to(self._present() + seconds)

    def sail_to(self, t_end: float) -> None:
        """Wait until the graph's sim time [s] is ``t_end``."""
        left = t_end - self._present()
        self.until(lambda: self.t >= t_end, 10 * max(left, 0.0) / self.rtf + 10, f"sim time {t_end:g} s ({left:g} s on)")

    def _call(self, future, what: str):
        self.until(future.done, 10, what)
        return future.result()

    def set(self, node: str, name: str, value) -> tuple[bool, str]:
        """``ros2 param set /node name value``: (successful, reason)."""
        from rclpy.parameter import Parameter

        client = self.clients[node]
        self.until(lambda: client.services_are_ready(), 10, f"/{node}'s parameter services")
        result = self._call(client.set_parameters([Parameter(name, value=value)]), f"{node} {name}").results[0]
        return result.successful, result.reason

    def dump(self, node: str) -> dict:
        """``ros2 param dump /node``: ``{/node: {ros__parameters: {...}}}``, nested at the dots."""
        from rclpy.parameter import parameter_value_to_python

        client = self.clients[node]
        names = list(self._call(client.list_parameters(), f"{node} list").result.names)
        values = self._call(client.get_parameters(names), f"{node} get").values
        body: dict = {}
        for name, value in sorted(zip(names, values)):
            *path, leaf = name.split(".")
            d = body
            for key in path:
                d = d.setdefault(key, {})
            d[leaf] = parameter_value_to_python(value)
        return {f"/{node}": {"ros__parameters": body}}
