"""The plant's protocol without DDS: every rule of lockstep, live stepping, contributions, watchdogs and the console.

Each test feeds :class:`PlantProtocol` the events the node would see and checks the decisions, in
microseconds; the same rules were tested only through the node graph before (12-42 s a test).
"""

from __future__ import annotations

import math

import pytest

from ship_base.units import NS
from ship_sim.lockstep import OWN_ECHO_WAIT, Finished, Integrate, Log, PlantProtocol, PlantRun, PublishState, SendCourse, StartLive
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
    assert p.command(1.0, AP, STEP, {"pod": 0.2}) == [] and p.k == 0 and p.contrib[AP] == {}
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
    assert p.lost == {ST} and p.contrib[ST] == {"fin": 0.3}
    out = p.command(2.2, ST, STEP, {"fin": 0.2})  # the current step: back
    assert p.lost == set() and not p.panel.is_active("controller_lost/stabilizer") and kinds(out) == []
    out = p.command(2.3, AP, STEP, {"pod": 0.1})
    assert out[0] == Integrate(STEP, (0.2, 0.1)) and p.pending == {AP, ST}


def test_a_scheduled_course_waits_for_the_autopilots_acknowledgement():
    p = protocol(setpoints=(SetpointEvent(time=0.0, course=math.radians(30)),))
    out = started(p)
    assert out[1:] == [SendCourse(math.radians(30))] and p.awaiting_ack is not None  # no state yet
    assert p.announced(1.0, math.radians(10)) == []  # another course: still waiting
    assert states(p.announced(1.1, math.radians(30) + 2 * math.pi)) == [0]  # the same course, any turn


def test_an_unacknowledged_course_goes_on_after_the_answer_timeout():
    p = protocol(setpoints=(SetpointEvent(time=0.0, course=0.5),), answer_timeout=6.0)
    started(p)
    assert states(p.poll(6.7, connected=True)) == [0] and p.awaiting_ack is None


def test_a_course_already_in_force_is_not_waited_for():
    p = protocol(setpoints=(SetpointEvent(time=0.0, course=0.5), SetpointEvent(time=0.1, course=0.5)))
    started(p)
    p.announced(1.0, 0.5)
    out = p.command(1.1, AP, 0, {"pod": 0.0})
    assert kinds(out) == ["Integrate", "SendCourse", "PublishState"]  # ordered again, but acknowledged already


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
    assert p.contrib == {AP: {}} and p.k == 0 and p.panel.is_active("rejected_input")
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
    assert p.stats.rejected_by_reason == {"future": 1, "old": 1} and p.contrib[AP] == {}
    p.command(1.0, AP, int(10.0 * NS), {"pod": 0.1})  # 9.9 s behind: a live command may lag
    assert p.contrib[AP] == {"pod": 0.1}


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
    assert p.command_vector() == (0.2, 0.3)
    for _ in range(25):
        tick(p)
        p.command(1.0, ST, p.t_ns, {"fin": 0.2})
    assert p.command_vector() == (0.2, 0.0)  # 5 s after its last command: the autopilot's pod share to zero
    assert p.panel.is_active("command_timeout/autopilot") and not p.panel.is_active("command_timeout/stabilizer")
    p.command(1.0, AP, p.t_ns, {"pod": 0.1})  # it is back: only its own alarm clears
    assert not p.panel.is_active("command_timeout/autopilot") and p.command_vector() == (0.2, 0.1)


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


def _run_live(p, steps: int) -> list[SendCourse]:
    """``steps`` live ticks with the autopilot commanding each; the SendCourse decisions made."""
    sent = []
    for _ in range(steps):
        out = tick(p)
        p.command(1.0, AP, p.t_ns, {"pod": 0.0})
        sent += [d for d in out if isinstance(d, SendCourse)]
    return sent


def _one_resend_of(p: PlantProtocol, course: float) -> None:
    """``course`` in force, the autopilot behind on an older order: exactly one re-send of it (one differ period)."""
    p.setpoint(1.0, math.radians(5.0))
    p.setpoint(1.0, course)
    p.announced(1.0, math.radians(5.0))
    assert len(_run_live(p, 30)) == 1


def test_the_console_resends_the_course_in_force_to_an_autopilot_on_another():
    p = _live()
    p.announced(1.0, math.radians(10))
    p.setpoint(1.0, math.radians(40))  # a user's order that the autopilot missed
    sent = _run_live(p, 30)
    assert sent and all(d.resend and d.course == pytest.approx(math.radians(40)) for d in sent)
    assert p.t - 0.0 >= 2.0  # after the differ period (2 s of sim time)


def test_the_plants_own_resend_coming_back_is_no_order():
    """A re-send of the older course, heard after a newer order queued before it, must not win (a loaded fuzz)."""
    p = _live()
    behind, old, new = math.radians(5.0), math.radians(8.3), math.radians(10.0)
    p.setpoint(1.0, behind)
    p.setpoint(1.0, old)
    p.announced(1.0, behind)  # an autopilot behind: the console re-sends the old course after its differ period
    resent = _run_live(p, 30)
    assert resent and resent[0].course == pytest.approx(old)
    p.setpoint(1.0, new)  # the newest order, queued before the re-sends came back
    for d in resent:
        p.setpoint(1.0, d.course)  # the plant's own messages coming back
    assert p.console.course == pytest.approx(new)
    p.announced(1.0, old)  # the autopilot, too, heard a re-send last
    again = _run_live(p, 30)
    assert again and all(d.course == pytest.approx(new) for d in again)


def test_a_course_taken_from_an_announcement_and_sent_again_before_its_order_is_heard():
    """A lagging plant: the autopilot announced X before the plant read X's order; the console sent X again; the
    queued order X, a newer order and then the plant's own X arrive. The newer order must stay in force."""
    p = _live()
    older, x, newest = math.radians(5.0), math.radians(8.36), math.radians(10.0)
    p.setpoint(1.0, older)
    p.announced(1.0, older)
    p.announced(1.0, x)  # the autopilot took X first: the console takes it as the course in force
    assert p.console.course == pytest.approx(x)
    p.announced(1.0, older)  # and the autopilot falls behind: the console sends X again
    resent = _run_live(p, 30)
    assert resent and all(d.course == pytest.approx(x) for d in resent)
    p.setpoint(2.0, x)  # X's order, queued before the re-sends
    p.setpoint(2.0, newest)
    for d in resent:
        p.setpoint(2.0, d.course)  # the plant's own copies
    assert p.console.course == pytest.approx(newest)


def test_each_own_message_is_taken_back_once():
    p = _live()
    course = math.radians(8.3)
    _one_resend_of(p, course)
    p.setpoint(1.0, math.radians(20.0))
    p.setpoint(1.0, course)  # the plant's own
    assert p.console.course == pytest.approx(math.radians(20.0))
    p.setpoint(1.0, course)  # the same course again: someone else's order
    assert p.console.course == pytest.approx(course)


def test_an_own_message_never_heard_back_is_forgotten():
    """Lost on its way back (a flood), it must not swallow an outside order of the same course later on."""
    p = _live()
    course = math.radians(8.3)
    _one_resend_of(p, course)  # never heard back
    later = p.stats.wall_start + 3.0 + OWN_ECHO_WAIT  # wall time after the live ticks, and the wait, have passed
    p.setpoint(later, math.radians(20.0))
    p.setpoint(later, course)  # a user's order of 8.3
    assert p.console.course == pytest.approx(course)


def test_the_summary_says_whether_the_run_was_complete():
    p = protocol(controllers=(), duration=1.0)
    started(p)
    s = p.summary(now=5.0)
    assert s["complete"] and s["steps"] == 10 and s["mode"] == "lockstep" and s["sim_time_s"] == pytest.approx(1.0)
    q = protocol(duration=1.0)
    started(q)
    assert not q.summary(now=5.0)["complete"]  # stopped at step 0


# ---- the recorder, waited for with slack ---------------------------------------------------
def test_lockstep_runs_at_most_the_log_slack_ahead_of_the_recorder():
    """No controller to wait for: without the recorder the run would go to its end at once."""
    p = protocol(controllers=(), duration=10.0, log_slack=1.0, log_wait=5.0)
    out = started(p)
    assert states(out)[-1] == 11 * STEP and not p.done  # t = 1.1 s published: 1.1 s ahead of the log's 0; waits
    assert p.stats.log_waits == 1
    assert states(p.logged(1.0, 5 * STEP))[-1] == 16 * STEP  # the recorder at 0.5 s: on until 1.1 s ahead of it
    assert p.logged(1.05, 5 * STEP) == []  # the same report again: nothing more
    out = p.logged(1.1, 10 * STEP)  # the recorder at 1.0 s: on to 2.1 s
    assert states(out)[-1] == 21 * STEP
    out = p.logged(1.2, 100 * STEP)  # caught up: to the end
    assert isinstance(out[-1], Finished) and out[-1].complete


def test_a_silent_recorder_is_given_up_on_after_the_log_wait():
    p = protocol(controllers=(), duration=10.0, log_slack=1.0, log_wait=5.0)
    started(p)
    assert p.poll(5.0, connected=True) == [] and p.t_ns == 11 * STEP  # 4.4 s of wall time: still waiting
    out = p.poll(5.7, connected=True)
    assert any(isinstance(d, Log) and "going on without it" in d.text for d in out)
    assert states(out)[-1] == 22 * STEP and p.stats.log_waits_given_up == 1  # another slack's worth, then waits again


def test_without_a_recorder_in_the_run_nothing_waits_for_it():
    out = started(protocol(controllers=(), duration=10.0))
    assert isinstance(out[-1], Finished) and states(out)[-1] == 100 * STEP


def test_a_lockstep_run_ends_only_once_the_recorder_has_its_last_state():
    p = protocol(controllers=(), duration=1.0, log_slack=5.0, log_wait=5.0)
    out = started(p)
    assert states(out)[-1] == 10 * STEP and not p.done  # the last state is out; the log is not there yet
    assert p.logged(1.0, 9 * STEP) == [] and not p.done
    out = p.logged(1.1, 10 * STEP)
    assert isinstance(out[-1], Finished) and out[-1].complete
