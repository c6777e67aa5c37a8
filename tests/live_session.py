"""A test's own ROS client session beside a live graph (test helper)."""

from __future__ import annotations

from contextlib import contextmanager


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
        rclpy.try_shutdown(context=context)
