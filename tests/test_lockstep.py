"""The plant's stepper, arbiter and console without DDS: every rule of lockstep, live stepping, contributions, watchdogs and the console.

Each test feeds :class:`PlantProtocol` the events the node would see and checks the decisions, in
microseconds; the same rules were tested only through the node graph before (12-42 s a test).
"""

from __future__ import annotations

import math

import pytest

from ship_base.units import NS
from ship_sim.lockstep import Finished, Integrate, Log, PlantProtocol, PlantRun, PublishState, SendOrder, StartLive
from ship_sim.scenario import SetpointEvent

AP, ST = "autopilot", "stabilizer"
OWNED = {AP: ("pod",), ST: ("fin", "pod")}
STEP = NS // 10  # 0.1 s control period


def protocol(controllers=(AP,), lockstep=True, duration=10.0, **kw) -> PlantProtocol:
    run = PlantRun(lockstep=lockstep, duration=duration, controllers=controllers, settle=0.5, **kw)
    return PlantProtocol(run, 0.1, ("fin", "pod"), OWNED, now=0.0)


def started(p: PlantProtocol) -> list:
    assert p.poll(0.0, connected=True) == []  # connected: the settle time starts
    return p.poll(0.6, connected=True)


def tick(p: PlantProtocol) -> list:
    """One live tick on time: at the wall time the next state is due."""
    published = p.k + 1 if p._published else 0
    return p.live_tick(p.stats.wall_start + published * 0.1 / p.run.rtf + 1e-9)


def kinds(decisions) -> list[str]:
    return [type(d).__name__ for d in decisions if not isinstance(d, Log)]


def states(decisions) -> list[int]:
    return [d.t_ns for d in decisions if isinstance(d, PublishState)]


def test_start_waits_for_every_reader_then_the_settle_time():
    p = protocol()
    assert p.poll(0.0, connected=False) == [] and not p.started
    assert p.poll(1.0, connected=True) == []  # connected now; the settle (0.5 s) starts
    assert kinds(p.poll(1.4, connected=True)) == []
    assert kinds(p.poll(1.6, connected=True)) == ["PublishState"] and p.pending == {AP}


def test_a_graph_that_never_connects_ends_the_run_incomplete():
    p = protocol(start_timeout=30.0)
    out = p.poll(31.0, connected=False)
    assert isinstance(out[-1], Finished) and out[-1].complete is False and p.done


def test_one_period_per_answer_with_the_answer_applied():
    p = protocol()
    assert states(started(p)) == [0]
    out = p.command(1.0, AP, 0, {"pod": 0.2})
    assert out[0] == Integrate(0, (0.0, 0.2)) and states(out) == [STEP]
    assert p.pending == {AP} and p.k == 1


def test_contributions_to_one_actuator_add_up():
    p = protocol(controllers=(AP, ST))
    started(p)
    assert p.command(1.0, AP, 0, {"pod": 0.3}) == []  # still waiting for the stabilizer
    out = p.command(1.0, ST, 0, {"fin": 0.1, "pod": -0.05})
    assert out[0] == Integrate(0, (0.1, pytest.approx(0.25)))


def test_an_answer_to_another_step_is_not_this_steps():
    p = protocol()
    started(p)
    assert p.command(1.0, AP, STEP, {"pod": 0.2}) == [] and p.k == 0 and p.arbiter.contrib[AP] == {}
    assert kinds(p.command(1.0, AP, 0, {"pod": 0.1})) == ["Integrate", "PublishState"]


def test_a_silent_controller_is_held_then_lost_then_readmitted():
    p = protocol(answer_timeout=6.0, lost_after=2)
    started(p)
    p.command(1.0, AP, 0, {"pod": 0.2})  # step 0 answered; state of step 1 out, deadline 7.0
    out = p.poll(7.5, connected=True)
    assert out[1] == Integrate(STEP, (0.0, 0.2))  # its last command held
    assert p.stats.timeouts[AP] == 1 and AP not in p.lost and p.k == 2
    out = p.poll(14.0, connected=True)
    assert AP in p.lost and p.panel.is_active("controller_lost/autopilot")
    # not waited for any more: the plant runs to the end on the held command (duration 10 s)
    assert p.done and p.k == 100
    assert isinstance(out[-1], Finished) and out[-1].complete and p.stats.timeouts[AP] == 2


def test_readmission_in_a_run_with_two_controllers():
    p = protocol(controllers=(AP, ST), answer_timeout=1.0, lost_after=1)
    started(p)
    p.command(0.5, AP, 0, {"pod": 0.1})
    p.poll(2.0, connected=True)  # the stabilizer missed step 0: lost; step 1 waits for the autopilot only
    assert p.lost == {ST} and p.pending == {AP} and p.k == 1
    p.command(2.1, ST, 0, {"fin": 0.3})  # late answer to step 0 from a lost controller: taken, not readmitted
    assert p.lost == {ST} and p.arbiter.contrib[ST] == {"fin": 0.3}
    out = p.command(2.2, ST, STEP, {"fin": 0.2})  # the current step: back
    assert p.lost == set() and not p.panel.is_active("controller_lost/stabilizer") and kinds(out) == []
    out = p.command(2.3, AP, STEP, {"pod": 0.1})
    assert out[0] == Integrate(STEP, (0.2, 0.1)) and p.pending == {AP, ST}


def test_a_scheduled_course_waits_for_the_autopilots_acknowledgement_of_that_order():
    p = protocol(setpoints=(SetpointEvent(time=0.0, course=math.radians(30)),))
    out = started(p)
    assert out[1:] == [SendOrder(math.radians(30), 0)] and p.console.awaiting_ack == 0  # no state yet
    assert p.announced(1.0, math.radians(30), -1) == []  # an announcement of another stamp: not this order's
    assert states(p.announced(1.1, math.radians(30), 0)) == [0]  # stamped with the order's stamp: acknowledged


def test_an_unacknowledged_course_goes_on_after_the_answer_timeout():
    p = protocol(setpoints=(SetpointEvent(time=0.0, course=0.5),), answer_timeout=6.0)
    started(p)
    assert states(p.poll(6.7, connected=True)) == [0] and p.console.awaiting_ack is None


def test_every_order_is_waited_for_whatever_its_value():
    """The same course ordered again is an order like any other: its acknowledgement is its own stamp's."""
    p = protocol(setpoints=(SetpointEvent(time=0.0, course=0.5), SetpointEvent(time=0.1, course=0.5)))
    started(p)
    p.announced(1.0, 0.5, 0)
    out = p.command(1.1, AP, 0, {"pod": 0.0})
    assert kinds(out) == ["Integrate", "SendOrder"] and p.console.awaiting_ack == STEP
    assert states(p.announced(1.2, 0.5, STEP)) == [STEP]


def test_a_users_setpoint_is_the_course_in_force_at_once():
    p = protocol(lockstep=False, duration=None)
    p.poll(0.0, True)
    p.poll(0.6, True)
    assert p.setpoint(math.radians(45.0)) == [SendOrder(math.radians(45.0), 0)] and p.console.course == pytest.approx(math.radians(45.0))
    assert p.setpoint(math.radians(45.0)) == [SendOrder(math.radians(45.0), 0)]  # the same again: an order like any other
    assert p.stats.orders == 2


def test_a_run_without_controllers_runs_to_its_end_at_once():
    p = protocol(controllers=(), duration=1.0)
    out = started(p)
    assert states(out) == [k * STEP for k in range(11)] and p.done and p.stats.steps == 10


def test_commands_from_roles_outside_the_run_or_for_actuators_they_do_not_own_are_refused():
    p = protocol(controllers=(AP,))
    started(p)
    p.command(1.0, ST, 0, {"fin": 0.5})
    p.command(1.0, AP, 0, {"fin": 0.5})
    assert p.stats.rejected == 2 and p.stats.rejected_by_reason == {"role": 1, "not_owned": 1}
    assert p.arbiter.contrib == {AP: {}} and p.k == 0 and p.panel.is_active("rejected_input")
    alarm = p.panel.active["rejected_input"]
    assert ("count", "2") in alarm.values and "fin" in alarm.message


def test_stamps_from_the_future_and_live_commands_from_the_far_past_are_refused():
    p = protocol(lockstep=False, duration=None)
    p.poll(0.0, True)
    assert isinstance(p.poll(0.6, True)[-1], StartLive)
    for _ in range(200):  # 20 s of live steps
        tick(p)
    assert p.t == pytest.approx(19.9)
    p.command(1.0, AP, int(21.0 * NS), {"pod": 0.1})  # 1.1 s ahead
    p.command(1.0, AP, int(9.8 * NS), {"pod": 0.1})  # 10.1 s behind
    assert p.stats.rejected_by_reason == {"future": 1, "old": 1} and p.arbiter.contrib[AP] == {}
    p.command(1.0, AP, int(10.0 * NS), {"pod": 0.1})  # 9.9 s behind: a live command may lag
    assert p.arbiter.contrib[AP] == {"pod": 0.1}


def test_rejection_counts_are_exact_and_the_alarm_clears_with_the_final_count():
    p = protocol(lockstep=False, duration=None, rejected_clear=1.0)
    p.poll(0.0, True)
    p.poll(0.6, True)
    for i in range(1000):
        p.reject(AP, "malformed", f"garbage {i}")
    assert p.stats.rejected == 1000 and p.panel.is_active("rejected_input")
    for _ in range(12):
        tick(p)
    assert not p.panel.is_active("rejected_input")
    cleared = [a for a in p.panel.due(p.t) if a.name == "plant/rejected_input"][-1]
    assert "1000 rejected in all" in cleared.message


def test_a_silent_contribution_returns_to_neutral_after_the_hold_time():
    p = protocol(controllers=(AP, ST), lockstep=False, duration=None, command_hold=5.0)
    p.poll(0.0, True)
    p.poll(0.6, True)
    tick(p)
    p.command(1.0, AP, 0, {"pod": 0.3})
    p.command(1.0, ST, 0, {"fin": 0.2})
    for _ in range(30):  # 3 s: the stabilizer commands on, the autopilot falls silent
        tick(p)
        p.command(1.0, ST, p.t_ns, {"fin": 0.2})
    assert p.arbiter.vector() == (0.2, 0.3)
    for _ in range(25):
        tick(p)
        p.command(1.0, ST, p.t_ns, {"fin": 0.2})
    assert p.arbiter.vector() == (0.2, 0.0)  # 5 s after its last command: the autopilot's pod share to zero
    assert p.panel.is_active("command_timeout/autopilot") and not p.panel.is_active("command_timeout/stabilizer")
    p.command(1.0, AP, p.t_ns, {"pod": 0.1})  # it is back: only its own alarm clears
    assert not p.panel.is_active("command_timeout/autopilot") and p.arbiter.vector() == (0.2, 0.1)


def test_live_ticks_publish_the_start_then_integrate_and_finish_at_the_end():
    p = protocol(lockstep=False, duration=0.2)
    p.poll(0.0, True)
    assert p.poll(0.6, True)[-1] == StartLive(0.1)
    assert kinds(tick(p)) == ["PublishState"]
    assert kinds(tick(p)) == ["Integrate", "PublishState"]
    assert kinds(tick(p)) == ["Integrate", "PublishState"]
    assert kinds(tick(p)) == ["Finished"] and p.done and p.t == pytest.approx(0.2)


def test_a_late_live_tick_catches_up_with_the_wall_clock():
    p = protocol(lockstep=False, duration=None, rtf=10.0)
    p.poll(0.0, True)
    assert p.poll(0.6, True)[-1] == StartLive(0.01)
    tick(p)
    assert states(p.live_tick(0.6 + 0.045)) == [STEP * k for k in (1, 2, 3, 4)]  # 35 ms late at 10x: the periods due
    assert kinds(p.live_tick(0.6 + 0.046)) == []  # a tick early: nothing is due
    late = p.live_tick(0.6 + 10.0)  # a 10 s stall: at most max_catch_up periods at once
    assert len(states(late)) == p.run.max_catch_up


def _live() -> PlantProtocol:
    """A live protocol whose graph has connected and whose run has started."""
    p = protocol(lockstep=False, duration=None)
    p.poll(0.0, True)
    p.poll(0.6, True)
    return p


def test_a_live_command_stamped_before_the_last_one_taken_is_a_replay_and_refused():
    p = _live()
    for _ in range(5):
        tick(p)
    assert p.command(1.0, AP, 4 * STEP, {"pod": 0.2}) == [] and p.arbiter.contrib[AP] == {"pod": 0.2}
    out = p.command(1.1, AP, 2 * STEP, {"pod": -0.3})  # the graph's own command of 0.2 s, sent again
    assert "replay" in p.stats.rejected_by_reason and p.arbiter.contrib[AP] == {"pod": 0.2} and "before that of the last" in out[0].text
    assert p.command(1.2, AP, 4 * STEP, {"pod": 0.1}) == [] and p.arbiter.contrib[AP] == {"pod": 0.1}  # the same stamp: not older


def test_the_summary_says_whether_the_run_was_complete():
    p = protocol(controllers=(), duration=1.0)
    started(p)
    s = p.summary(now=5.0)
    assert s["complete"] and s["steps"] == 10 and s["mode"] == "lockstep" and s["sim_time_s"] == pytest.approx(1.0)
    q = protocol(duration=1.0)
    started(q)
    assert not q.summary(now=5.0)["complete"]  # stopped at step 0


# ---- the recorder is passive: nobody waits for it --------------------------------------------
def test_nothing_waits_for_the_recorder():
    out = started(protocol(controllers=(), duration=10.0))
    assert isinstance(out[-1], Finished) and states(out)[-1] == 100 * STEP


# ---- the console alone (the lockstep loop keeps its schedule with it too) --------------------
def test_an_order_falls_due_at_the_first_step_at_or_after_its_time_compass_wrapped():
    from ship_sim.console import Console

    late, early = SetpointEvent(time=0.05, course=7.0), SetpointEvent(time=0.0, course=-0.5)
    c = Console((early, late))
    assert c.due(0) == [early] and c.due(0) == []  # each order once
    assert c.due(STEP) == [late]  # off the control grid: the next step's
    assert c.order(7.0) == pytest.approx(7.0 - 2 * math.pi) and c.order(-0.5) == pytest.approx(2 * math.pi - 0.5) == c.course
