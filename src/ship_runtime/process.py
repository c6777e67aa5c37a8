"""A node process from start to exit: bringup's gate, ``rclpy.init``, spinning until done or signalled, delivering
what it published, shutting down; and the nodes' one ``main()`` (:func:`node_main`).

rclpy's EventsExecutor does not wake up on SIGINT by itself (measured here: ``spin()`` ignores it), so
:func:`spin` installs handlers that set a flag the loop checks.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any, Callable, Sequence

from ship_base.config import ConfigError
from ship_msgs import rosenv

#: The environment variable naming the file a node waits for before it creates its node: bringup's gate, opened once its
#: claim on the ROS domain holds (a refused graph's nodes publish nothing).
GATE_ENV = "SHIP_BRIDGE_GATE"

#: Exit code of a node that cannot start (bad configuration): bringup reports it and stops the graph.
STARTUP_FAILURE = 2

#: The environment variable with bringup's pid, for :func:`die_with_parent`.
PARENT_ENV = "SHIP_BRIDGE_PARENT"


def die_with_parent(environ: dict[str, str] | None = None) -> None:
    """Ask Linux to SIGTERM this process when bringup (pid :data:`PARENT_ENV`) ends, SIGKILL included, so no node
    outlives it (``PR_SET_PDEATHSIG``); exit at once if bringup ended before the request took hold.

    Asked by the child itself, first thing in :func:`node_main`: asked between fork and exec (``preexec_fn``) it ran
    Python in the child of a process with threads (bringup's domain claim), and the child once printed ``Exception
    ignored ... release unlocked lock``.
    """
    parent = (os.environ if environ is None else environ).get(PARENT_ENV, "")
    if not parent.isdigit() or sys.platform != "linux":
        return
    import ctypes

    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        return
    if os.getppid() != int(parent):
        sys.exit(f"bringup (pid {parent}) ended before this node started")


def wait_at_gate(environ: dict[str, str] | None = None, poll: float = 0.02) -> bool:
    """Wait until bringup's gate (:data:`GATE_ENV`) is open; False if a signal (bringup stopping it) came first."""
    gate = (os.environ if environ is None else environ).get(GATE_ENV)
    try:
        while gate and not os.path.exists(gate):
            time.sleep(poll)
    except KeyboardInterrupt:
        return False
    return True


def spin(executor, done=lambda: False, period: float = 0.05, drain: Callable[[], int] | None = None,
         quiet: float = 0.5, drain_max: float = 3.0) -> str | None:
    """Spin ``executor`` until ``done()`` or SIGINT/SIGTERM; return the signal's name, if any.

    The process's own handlers set a flag that the loop checks every ``period`` seconds (module
    docstring). Call after ``rclpy.init`` (which installs rclpy's handlers; these replace them).
    Each turn of the loop hands the executor a whole ``period`` (``spin_until_future_complete`` of a future never
    done): ``spin_once`` returned to Python after each message, and the recorder's backlog at the end of a lockstep run
    took half a second longer that way (1.57 s against 1.09 s after 500 s of the ore carrier).

    With ``drain`` (a count of messages handled) the spin goes on after a signal until ``quiet``
    wall seconds pass without a new message, ``drain_max`` at most: a recorder that a loaded host
    holds back still writes what is queued for it (bringup stops it last, after everyone else).
    """
    caught: list[str] = []

    def handler(signum, frame):
        caught.append(signal.Signals(signum).name)

    from rclpy.task import Future

    never = Future()
    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        while not caught and not done():
            executor.spin_until_future_complete(never, timeout_sec=period)
        if caught and drain is not None:
            end, last, seen = time.monotonic() + drain_max, time.monotonic(), drain()
            while time.monotonic() < min(end, last + quiet):
                executor.spin_until_future_complete(never, timeout_sec=period)
                handled = drain()
                if handled != seen:
                    seen, last = handled, time.monotonic()
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    return caught[0] if caught else None


def run_node(make, ros_args: list[str] | None = None, done_attr: str | None = None, stats: Path | None = None,
             drain_attr: str | None = None, deliver: float = 1.0):
    """Run one node process: ``rclpy.init``, build the wrapper with ``make()``, spin, shut down.

    It first waits at bringup's gate (:func:`wait_at_gate`): stopped there, it returns None having created nothing.
    ``make`` returns an object with a ``.node`` (an rclpy Node); with ``done_attr`` the spin ends
    when that attribute of the object becomes true (the plant's end of run). With ``stats`` the
    wrapper's ``stats()`` (a dict) is written there as JSON at exit. With ``drain_attr`` (a method
    of the wrapper counting the messages it handled) the node takes what is queued before it
    exits (:func:`spin`). ``deliver``: wall seconds to wait at its end for the readers to acknowledge what the node
    published (:func:`delivered`); 1 s at most when a signal stopped it. Returns the wrapper (for the caller's summary), also after SIGINT/SIGTERM.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor

    if not wait_at_gate():
        return None
    rclpy.init(args=["--ros-args", *ros_args] if ros_args else None)
    wrapper = None
    try:
        wrapper = make()
        executor = EventsExecutor()
        executor.add_node(wrapper.node)
        if spin(executor, done=(lambda: getattr(wrapper, done_attr)) if done_attr else (lambda: False),
                drain=getattr(wrapper, drain_attr) if drain_attr else None):
            deliver = min(deliver, 1.0)  # stopped by a signal: bringup gives it a few seconds, and a killed reader never acks
    except ExternalShutdownException:
        deliver = min(deliver, 1.0)
    finally:
        if wrapper is not None:
            delivered(wrapper.node, deliver)
        rclpy.try_shutdown()
        if stats is not None and wrapper is not None and hasattr(wrapper, "stats"):
            stats.write_text(json.dumps(wrapper.stats(), indent=2))
    return wrapper


def delivered(node, timeout: float = 1.0) -> None:
    """Wait until the readers have acknowledged what ``node`` published, ``timeout`` wall s in all at most.

    A node that exits right after its last publish takes with it what a loaded reader has not yet
    received (the shared-memory port overflows and the retransmission needs the writer): a lockstep
    plant stopped by Ctrl-C lost its last 10 s of states to the recorder that way.
    """
    from rclpy.duration import Duration

    end = time.monotonic() + timeout
    for pub in list(node.publishers):
        left = end - time.monotonic()
        if left <= 0.0:
            break
        try:
            pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        except RuntimeError:  # rclpy's InvalidHandle or RCLError: a publisher already destroyed, nothing to wait for
            pass


def node_main(role: str, prepare: Callable[[Any], Callable[[], Any]], ros_args: Sequence[str], **run: Any) -> int:
    """A graph node's ``main()`` once its command line is parsed: the ROS environment, the run's key, then
    ``prepare(key)`` (the node's configuration from its run file; returns the ``make`` of :func:`run_node`) and
    :func:`run_node` with ``run``'s options.

    A :class:`~ship_base.config.ConfigError` from either (a bad run file or settings, a parameters file with a bad
    value) is one line ``<role>: <reason>`` on stderr and exit :data:`STARTUP_FAILURE`; 0 otherwise.
    """
    die_with_parent()
    rosenv.configure()
    try:
        run_node(prepare(rosenv.link_key()), list(ros_args), **run)
    except ConfigError as exc:
        print(f"{role}: {exc}", file=sys.stderr)
        return STARTUP_FAILURE
    return 0
