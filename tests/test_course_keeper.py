"""The console's course in force (ship_bridge.course_keeper), ROS-free."""

from __future__ import annotations

import math

import pytest

from ship_base.units import NS, same_angle
from ship_sim.course_keeper import CourseKeeper

D = math.radians


def _run(keeper: CourseKeeper, start_s: float, end_s: float, silent: bool = False, step_s: float = 0.1) -> list[tuple[float, float]]:
    """Re-sends between two sim times as (t [s], course [deg])."""
    out = []
    for k in range(int(round(start_s / step_s)), int(round(end_s / step_s))):
        course = keeper.resend(int(round(k * step_s * NS)), silent)
        if course is not None:
            out.append((round(k * step_s, 6), round(math.degrees(course), 6)))
    return out


def test_nothing_is_sent_while_the_autopilot_steers_the_ordered_course():
    keeper = CourseKeeper()
    keeper.order(D(30.0))
    keeper.announce(D(30.0))
    assert _run(keeper, 0.0, 10.0) == []


def test_an_autopilot_on_another_course_gets_the_order_again_after_the_differ_period_then_every_period():
    keeper = CourseKeeper(differ_period=3 * NS)
    keeper.order(D(0.0))
    keeper.announce(D(0.0))
    keeper.order(D(40.0))  # the autopilot missed this one: it stays on 000
    assert _run(keeper, 0.0, 9.95) == [(3.0, 40.0), (6.0, 40.0), (9.0, 40.0)]
    keeper.announce(D(40.0))
    assert _run(keeper, 10.0, 16.0) == []


def test_a_silent_autopilot_hears_the_course_every_silent_period():
    keeper = CourseKeeper(silent_period=7 * NS // 10)
    keeper.order(D(-20.0))
    assert _run(keeper, 0.0, 2.25, silent=True) == [(0.0, 340.0), (0.7, 340.0), (1.4, 340.0), (2.1, 340.0)]


def test_a_new_order_gives_the_autopilot_the_differ_period_to_take_it_up():
    keeper = CourseKeeper(differ_period=2 * NS)
    keeper.order(D(10.0))
    keeper.announce(D(0.0))
    assert _run(keeper, 0.0, 1.55) == []  # 10 deg not yet taken up
    keeper.order(D(20.0))  # a new order at 1.5 s: its own 2 s, not what is left of the old one
    assert _run(keeper, 1.6, 3.45) == [] and _run(keeper, 3.5, 3.75) == [(3.6, 20.0)]


def test_before_any_order_nothing_is_sent():
    """Start-up race: a user's first setpoint reaches the autopilot but not yet the console."""
    keeper = CourseKeeper()
    assert _run(keeper, 0.0, 3.0) == [] and _run(keeper, 3.0, 4.0, silent=True) == []
    keeper.announce(D(0.0))  # engaged on its heading
    keeper.announce(D(40.0))  # the user's order, missed by the console
    assert _run(keeper, 4.0, 10.0) == []  # not undone
    assert keeper.course == pytest.approx(D(40.0))  # and held against a restarted autopilot
    assert _run(keeper, 10.0, 10.6, silent=True) == [(10.0, 40.0), (10.5, 40.0)]


def test_an_order_the_console_missed_becomes_the_course_in_force():
    """A one-shot order reaches the autopilot but not the console: re-sending the old course turned the ship back."""
    keeper = CourseKeeper(differ_period=2 * NS)
    keeper.order(D(20.0))
    keeper.announce(D(20.0))
    keeper.announce(D(21.0))  # the user's order 021, missed by the console
    assert _run(keeper, 0.0, 6.0) == [] and keeper.course == pytest.approx(D(21.0))
    keeper.order(D(22.0))
    keeper.announce(D(20.0))  # late news of an older order: the autopilot is behind, 022 stays in force
    assert _run(keeper, 6.0, 8.15) == [(8.0, 22.0)]


def test_a_restarted_autopilot_engaging_on_its_heading_gets_the_course_in_force():
    keeper = CourseKeeper(differ_period=2 * NS)
    keeper.order(D(30.0))
    keeper.announce(D(30.0))
    keeper.announce(D(115.0), engaging=True)  # silent before: a restart that engaged on the ship's heading
    assert keeper.course == pytest.approx(D(30.0)) and _run(keeper, 0.0, 2.15) == [(2.0, 30.0)]


def test_an_order_outranks_what_the_autopilot_announces():
    keeper = CourseKeeper()
    keeper.announce(D(0.0))
    keeper.order(D(90.0))
    assert _run(keeper, 0.0, 2.15) == [(2.0, 90.0)]


def test_same_angle_wraps_and_rejects_none():
    assert same_angle(D(359.9999999999), D(-0.0000000001))
    assert same_angle(0.0, 2 * math.pi)
    assert not same_angle(None, 0.0) and not same_angle(0.0, None)
    assert not same_angle(D(10.0), D(10.01))
