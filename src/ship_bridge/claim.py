"""Bringup's claim on its ROS domain: one graph per domain, decided by the graph's own discovery before any node starts."""

from __future__ import annotations

import os
import threading
import time
from typing import Optional

from ship_msgs import rosenv


class Claim:
    """This bringup's claim on its ROS domain, made before any node starts and held for the whole run.

    A ROS node named ``ship_bridge_claim_<wall ns>_<pid>_<host>`` in a thread of bringup's own. After
    ``window`` wall seconds of discovery, the oldest live claim on the domain wins
    (:func:`ship_msgs.graph.claims_before`): a graph already running has the oldest, and of two
    bringups started at the same moment exactly one runs, decided before either publishes anything
    on the graph's topics (the nodes start meanwhile and wait at bringup's gate,
    :func:`ship_runtime.process.wait_at_gate`). The window is longer than Fast DDS's participant
    announcement period (3 s): a new participant that missed the first replies finds the others at
    their next announcement (measured: with a 2 s window, 4 of 20 second graphs found the first one
    only after they had started). The thread goes on looking while the graph runs: an older claim found
    late (a host loaded so heavily that discovery took longer than the window) stops this graph
    (:attr:`conflict`). A claim whose process is gone on this host (killed by SIGKILL; its node stays
    in the ROS graph until its lease runs out) is stale and does not count.
    """

    def __init__(self, window: float = 3.5, period: float = 0.5):
        from ship_msgs.graph import claim_name

        self.window = window
        self.period = period
        self.name = claim_name(time.time_ns(), os.getpid())
        self.error: Optional[str] = None
        self.conflict: Optional[str] = None
        self._started = threading.Event()
        self._stop = threading.Event()
        self._looked = threading.Event()
        self._thread = threading.Thread(target=self._run, name="domain-claim", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from ship_msgs.graph import claims_before

        context = rclpy.Context()
        try:
            rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
            node = rclpy.create_node(self.name, context=context)
            ex = SingleThreadedExecutor(context=context)
            ex.add_node(node)
            start = time.monotonic()
            next_look = start + self.window
            while not self._stop.is_set():
                ex.spin_once(timeout_sec=0.05)
                if time.monotonic() >= next_look:
                    older = claims_before(self.name, node.get_node_names())
                    if older and self.conflict is None:
                        self.conflict = older[0]
                    self._looked.set()
                    next_look = time.monotonic() + self.period
        except Exception as exc:  # a claim that cannot look must not stop the run; say so
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            self._looked.set()
            rclpy.try_shutdown(context=context)

    def result(self) -> Optional[str]:
        """After the first look: why this domain is taken (one line), or None (this graph may start)."""
        self._looked.wait()
        if self.conflict is None:
            return None
        domain = os.environ.get("ROS_DOMAIN_ID", "0")
        other = (int(domain) + 1) % rosenv.SAFE_DOMAINS.stop if domain.isdigit() else 1
        return (f"ROS_DOMAIN_ID {domain} is taken by another ship-bridge graph (its claim {self.conflict} is older than this "
                f"one's); stop it, or start this one on another domain, e.g. ROS_DOMAIN_ID={other} python scripts/bringup.py ...")

    def release(self) -> None:
        """Give the claim up (bringup is leaving): the thread's ROS context is shut down before the process exits."""
        self._stop.set()
        self._thread.join()
