"""A test's own ROS client session beside a live graph (test helper)."""

from __future__ import annotations

import subprocess
import sys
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
            try:
                _, err = graph.proc.communicate(timeout=30)
            except subprocess.TimeoutExpired:  # a child still holds the pipe: say so, and leave it to its parent's death
                err = "(no words: a node still holds bringup's pipes)"
            print(f"bringup's last words (killed after a failure):\n{err[-4000:]}", file=sys.stderr)
        rclpy.try_shutdown(context=context)
