"""The tests' one wait for a condition: spin ROS (or poll) until it holds, or fail naming what was awaited (test helper).

Used by the test modules, ``live_session.py`` and ``hostile_peer.py`` alike: a test waits for what it
needs (a match, a message, a sim time), never for a span of wall time standing in for it.
"""

from __future__ import annotations

import time
from typing import Callable, Optional, TypeVar

T = TypeVar("T")


def spin_until(spin_once: Optional[Callable[..., object]], cond: Callable[[], T], timeout: float, what: str,
               period: float = 0.02) -> T:
    """Call ``spin_once(timeout_sec=period)`` until ``cond()`` is true; return that value.

    Parameters
    ----------
    spin_once : callable or None
        An executor's ``spin_once`` (or ``functools.partial(rclpy.spin_once, node)``); None polls
        ``cond`` every ``period`` s (a condition set by another thread).
    cond : callable
        The condition; checked before the first spin, so a condition already true costs nothing.
    timeout : float
        Wall seconds before giving up.
    what : str
        What is awaited, for the failure's message.

    Raises
    ------
    AssertionError
        ``timed out after <timeout> s waiting for <what>``.
    """
    end = time.monotonic() + timeout
    while True:
        value = cond()
        if value:
            return value
        if time.monotonic() >= end:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")
        if spin_once is None:
            time.sleep(period)
        else:
            spin_once(timeout_sec=period)
