"""The operator's status line (ROS-free)."""

import math

from ship_base.alarms import Level
from ship_bridge.status import StatusBoard



def test_the_line_shows_heading_course_steering_roll_fin_and_active_alarms():
    board = StatusBoard("pod")
    assert board.line() == "waiting for the plant's first state"
    board.state(12_300_000_000, {"yaw": (math.radians(-0.04), 0.0), "roll": (math.radians(1.25), 0.0),
                                        "pod": (math.radians(-3.0), 0.0), "fin": (math.radians(12.0), 0.0)})
    board.set_course(45.0)
    board.diagnostics([("autopilot/off_heading", int(Level.WARN), "off heading by 12 deg"),
                              ("plant/rejected_input", int(Level.WARN), "bad command")])
    line = board.line()
    assert "t=    12.3 s" in line
    assert "heading 000.0 deg" in line  # -0.04 deg is on the compass' zero, not 360.0
    assert "set course 045.0 deg" in line
    assert "pod   -3.0 deg" in line and "roll   +1.2 deg" in line and "fin  +12.0 deg" in line
    assert line.endswith("alarms: autopilot/off_heading (WARN), plant/rejected_input (WARN)")
    board.diagnostics([("autopilot/off_heading", int(Level.OK), "cleared")])
    assert board.line().endswith("alarms: plant/rejected_input (WARN)")


def test_the_cross_track_error_is_shown_while_the_autopilot_sends_it():
    board = StatusBoard("rudder")
    board.state(10_000_000_000, {"yaw": (0.0, 0.0), "rudder": (0.0, 0.0)})
    assert "xte" not in board.line()  # heading mode
    board.cross_track_error(-12.4)
    assert "xte    -12 m" in board.line()
    board.state(12_500_000_000, {"yaw": (0.0, 0.0), "rudder": (0.0, 0.0)})
    assert "xte" not in board.line()  # none for 2.5 s of sim time: back in heading mode


def test_the_autotune_is_shown_while_it_runs_and_how_it_ended_after():
    board = StatusBoard("rudder")
    board.state(10_000_000_000, {"yaw": (0.0, 0.0), "rudder": (0.0, 0.0)})
    assert "autotune" not in board.line()  # never ordered
    board.diagnostics([("autopilot/autotune", int(Level.WARN), "zigzag 10/10: 1 of 3 reversals")])
    assert "autotune: zigzag 10/10: 1 of 3 reversals" in board.line() and board.line().endswith("alarms: autopilot/autotune (WARN)")
    board.diagnostics([("autopilot/autotune", int(Level.OK), "done: kp 11.02, kd 510.6 s")])
    assert "autotune: done: kp 11.02, kd 510.6 s" in board.line() and board.line().endswith("alarms: none")
