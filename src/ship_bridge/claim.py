"""Bringup's claim on its ROS domain: one graph per domain, decided before any node starts.

Two layers. A lock file per domain in the host's temporary directory (:class:`HostLock`) decides at once, and for
certain, between the bringups of one host; when discovery stays on this host (``ROS_AUTOMATIC_DISCOVERY_RANGE`` of
``LOCALHOST``, the default that :func:`ship_msgs.rosenv.configure` sets, and no static peers) it is the whole decision.
Where discovery reaches further, the graph's own discovery decides after a window (:class:`Claim`). Either way a
claim node stays on the graph for the whole run, and an older claim found late stops this graph.
"""

from __future__ import annotations

import errno
import fcntl
import os
import tempfile
import threading
import time
from pathlib import Path
from typing import Mapping, Optional

from ship_msgs import rosenv

#: Variables that take discovery beyond this host (or past the range variable): a lock file cannot see such peers. A
#: Fast DDS profile may too, unless it is the project's own (:data:`ship_msgs.rosenv.DDS_PROFILE`: a heartbeat period).
WIDENING = ("ROS_STATIC_PEERS", "ROS_DISCOVERY_SERVER", *rosenv.PROFILE_VARIABLES)


def discovery_stays_on_host(environ: Mapping[str, str]) -> bool:
    """True if DDS discovery of ``environ`` reaches only this host: the range LOCALHOST and nothing that widens it."""
    return environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "") == "LOCALHOST" and not any(
        environ.get(v) not in (None, "", str(rosenv.DDS_PROFILE)) for v in WIDENING)


class HostLock:
    """An exclusive ``flock`` on ``<directory>/ship-bridge-graph-domain-<domain>.lock``, held by this process.

    The kernel releases it when the process ends, SIGKILL included: no stale lock is left. The holder writes its pid
    in the file, for the refusal's message. (A campaign worker's reservation of its domain is another file,
    :func:`ship_bridge.campaign.runner._claim_domain`: the graphs it starts lock the domain here.)

    Parameters
    ----------
    domain : str
        The ``ROS_DOMAIN_ID``.
    directory : Path, optional
        Where the lock files are; the system's temporary directory by default (``TMPDIR``).
    """

    def __init__(self, domain: str, directory: Optional[Path] = None):
        self.path = Path(directory or tempfile.gettempdir()) / f"ship-bridge-graph-domain-{domain}.lock"
        try:
            self._fd: Optional[int] = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
            writable = True
        except PermissionError:  # another user's file (0644 after their umask): a lock needs only a descriptor
            self._fd, writable = os.open(self.path, os.O_RDONLY), False
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EACCES):
                raise
            self.holder = os.pread(self._fd, 32, 0).decode(errors="replace").strip() or "?"
            os.close(self._fd)
            self._fd = None
            return
        self.holder = None
        if writable:
            os.ftruncate(self._fd, 0)
            os.pwrite(self._fd, f"{os.getpid()}\n".encode(), 0)

    @property
    def held(self) -> bool:
        """True while this process holds the lock."""
        return self._fd is not None

    def release(self) -> None:
        """Give the lock up (closing the descriptor releases it)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


class Claim:
    """This bringup's claim on its ROS domain, made before any node starts and held for the whole run.

    First the host's lock on the domain (:class:`HostLock`): held by another bringup, the claim is refused at once and
    makes no node. Then a ROS node named ``ship_bridge_claim_<wall ns>_<pid>_<host>`` in a thread of bringup's own.
    With discovery on this host only (:func:`discovery_stays_on_host`) the lock is the decision and :meth:`result`
    does not wait. Otherwise, after ``window`` wall seconds of discovery, the oldest live claim on the domain wins
    (:func:`ship_msgs.graph.claims_before`): a graph already running has the oldest, and of two bringups started at the
    same moment exactly one runs, decided before either publishes anything on the graph's topics (the nodes start
    meanwhile and wait at bringup's gate, :func:`ship_runtime.process.wait_at_gate`). The window is longer than Fast
    DDS's participant announcement period (3 s): a new participant that missed the first replies finds the others at
    their next announcement (measured: with a 2 s window, 4 of 20 second graphs found the first one only after they
    had started). The thread goes on looking while the graph runs: an older claim found late (a host loaded so heavily
    that discovery took longer than the window, or a graph of this host that the lock cannot see: another temporary
    directory) stops this graph (:attr:`conflict`). A claim whose process is gone on this host (killed by SIGKILL;
    its node stays in the ROS graph until its lease runs out) is stale and does not count.

    Parameters
    ----------
    window, period : float
        Wall seconds of discovery before the first look, and between the looks after it.
    environ : mapping, optional
        The ROS environment (``os.environ`` by default, after :func:`ship_msgs.rosenv.configure`).
    lock_dir : Path, optional
        The directory of the host's lock files (:class:`HostLock`).
    """

    def __init__(self, window: float = 3.5, period: float = 0.5, environ: Optional[Mapping[str, str]] = None,
                 lock_dir: Optional[Path] = None):
        from ship_msgs.graph import claim_name

        env = os.environ if environ is None else environ
        self.domain = env.get("ROS_DOMAIN_ID", "0")
        self.window = window
        self.period = period
        self.local = discovery_stays_on_host(env)
        self.lock = HostLock(self.domain, lock_dir)
        self.name = claim_name(time.time_ns(), os.getpid())
        self.error: Optional[str] = None
        self.conflict: Optional[str] = None
        self._stop = threading.Event()
        self._looked = threading.Event()
        self._thread = threading.Thread(target=self._run, name="domain-claim", daemon=True)
        if not self.lock.held:
            self.conflict = f"bringup pid {self.lock.holder} of this host, by its lock {self.lock.path}"
            self._looked.set()
        else:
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
                        self.conflict = f"its claim {older[0]} is older than this one's"
                    self._looked.set()
                    next_look = time.monotonic() + self.period
        except Exception as exc:  # a claim that cannot look must not stop the run; say so
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            self._looked.set()
            rclpy.try_shutdown(context=context)

    def result(self) -> Optional[str]:
        """Why this domain is taken (one line), or None (this graph may start): at once where the host's lock decides,
        after the first look of discovery otherwise."""
        if not self.local:  # (refused by the lock, the claim has looked already)
            self._looked.wait()
        if self.conflict is None:
            return None
        other = (int(self.domain) + 1) % rosenv.SAFE_DOMAINS.stop if self.domain.isdigit() else 1
        return (f"ROS_DOMAIN_ID {self.domain} is taken by another ship-bridge graph ({self.conflict}); stop it, or start "
                f"this one on another domain, e.g. ROS_DOMAIN_ID={other} python scripts/bringup.py ...")

    def release(self) -> None:
        """Give the claim up (bringup is leaving): the thread's ROS context is shut down, then the lock released."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        self.lock.release()
