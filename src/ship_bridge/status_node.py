"""Bringup's live status node: one line a second of the graph's own signed states and announcements, and the
Foxglove view, while the supervisor watches the children."""

from __future__ import annotations

import math
import time
from typing import Optional

from ship_bridge.claim import Claim
from ship_bridge.planning import Plan
from ship_bridge.supervisor import Child, Signals, Watch
from ship_msgs import rosenv
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey


def status_loop(p: Plan, key: LinkKey, children: list[Child], watch: Watch, t0: float, signals: Signals, claim: Claim,
                foxglove_port: Optional[int] = None) -> None:
    """Live mode: one status line a second (:class:`ship_bridge.status.StatusBoard`), until Ctrl-C, the plant's end or a
    conflict of the domain claim. The board shows only the graph's own signed states and announcements.

    ``foxglove_port``: also serve the graph's topics to Foxglove (:class:`ship_bridge.foxglove_view.FoxgloveView`).
    """
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    from ship_bridge.status import StatusBoard
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    from ship_msgs.convert import InvalidMessage, parse_joint_state, read_diagnostics, untagged_diagnostics

    board = StatusBoard(p.info.steering_joint)

    def on_state(data):
        try:
            ns, _, joints = parse_joint_state(data, key=key, topic=T.STATE.name)
        except InvalidMessage:
            return  # the plant and the controllers report bad or foreign states; the display shows the last good one
        board.state(ns, joints)

    def on_diagnostics(data):
        own = untagged_diagnostics(data, key)
        if own is not None:
            board.diagnostics(read_diagnostics(deserialize_message(own, DiagnosticArray)))

    def on_set_course(data):
        try:
            board.set_course(math.degrees(parse_joint_state(data, ("course",), key=key, topic=T.SET_COURSE.name)[2]["course"][0]))
        except InvalidMessage:
            pass

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)  # bringup's own handlers stop the graph in order
    try:
        node = Node("bridge_status")
        rosenv.subscribe(node, T.STATE, on_state, raw=True)
        rosenv.subscribe(node, T.SET_COURSE, on_set_course, raw=True)
        rosenv.subscribe(node, T.XTE_M, lambda msg: board.cross_track_error(msg.data))
        rosenv.subscribe(node, T.DIAGNOSTICS, on_diagnostics, raw=True)
        view = None
        if foxglove_port is not None:
            from ship_bridge.foxglove_view import FoxgloveView

            view = FoxgloveView(node, key, foxglove_port)
            print(f"bringup: Foxglove live view on {view.url} (layout: config/foxglove/ship_bridge.json)", flush=True)
        next_line = time.monotonic() + 1.0
        while children[0].alive and not signals.caught and not claim.conflict:
            rclpy.spin_once(node, timeout_sec=0.1)
            watch.check(children, t0)
            if time.monotonic() >= next_line:
                next_line += 1.0
                print(board.line(), flush=True)
        if view is not None:
            view.stop()
    finally:
        rclpy.try_shutdown()
