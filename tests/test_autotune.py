"""The autotune state machine (ship_autopilot.autotune), ROS-free: its phases, the switch's bound, refusals, aborts, and the
loaded ore carrier's next 30 deg course change with the autotuned gains against the shipped ones."""

from __future__ import annotations

import math
from concurrent.futures import Executor, Future, ThreadPoolExecutor

import numpy as np
import pytest

from ship_autopilot.autotune import Autotune
from ship_autopilot.retune import AutotuneSettings, Cancelled, Disturbance, Phase, Tuned, measured_disturbance, tuning_params
from ship_autopilot.sea_trial import constraints_met, sea_trial
from ship_autopilot.core import AutopilotCore
from ship_autopilot.identify import IdentificationRefused, ManoeuvreRecord, Nomoto, NomotoFit, simulate_nomoto
from ship_autopilot.pd import PDGains, load_gains
from ship_base.alarms import AlarmName, Level
from ship_base.config import ConfigError, load
from ship_base.units import DEG, NS, wrap_to_pi
from ship_sim.yaw_disturbance import YawDisturbance
from ship_sim.vessel import VesselContext, load_vessel

LOADED = load_vessel("ore_carrier_loaded")
OLD = PDGains(kp=14.635229, kd=653.193649)  # config/gains/default.yaml
NEW = PDGains(kp=11.0, kd=510.0)
SHORT = AutotuneSettings(reversals=3)
DT = 0.1


class HeldExecutor(Executor):
    """Runs a job only when the test says (:meth:`release`): the worker's result arrives at a state of the test's choosing."""

    def __init__(self):
        self.jobs: list = []

    def submit(self, fn, *args, **kwargs):
        future: Future = Future()
        self.jobs.append((future, fn, args))
        return future

    def release(self) -> None:
        for future, fn, args in self.jobs:
            try:
                future.set_result(fn(*args))
            except Exception as exc:  # noqa: BLE001 - what the job raised is the future's
                future.set_exception(exc)


class Recording(ThreadPoolExecutor):
    """A thread pool that keeps its futures, so that a test can wait for its worker (a condition, not a sleep)."""

    futures: list

    def submit(self, fn, *args, **kwargs):
        future = super().submit(fn, *args, **kwargs)
        self.futures = [*getattr(self, "futures", []), future]
        return future


def fake_fit(model: Nomoto) -> NomotoFit:
    return NomotoFit(model=model, se_K=0.0, se_T=0.0, se_offset=0.0, fit_rate=100.0, fit_heading=100.0, residual_rms=0.0, samples=1,
                     reversals=3)


def tuned_to(gains: PDGains):
    """A job that identifies nothing and returns ``gains`` (the machine's logic without the fit's and the RCGA's cost)."""
    p = LOADED.params

    def job(record, known, settings, progress):
        job.records.append(record)
        return Tuned(fake_fit(Nomoto(p.K, p.T1, p.T2, p.T3)), Disturbance(0.0, DT), False, gains, {}, 0.0)

    job.records = []
    return job


def refusing(reason: str):
    def job(record, known, settings, progress):
        raise IdentificationRefused(reason, "as the test says")

    return job


class Sea:
    """The loaded ore carrier steered by an autopilot core with an autotune, one state at a time."""

    def __init__(self, machine: Autotune, course: float = 45.0 * DEG, gains: PDGains = OLD):
        self.core = AutopilotCore(gains, LOADED.steering_limit, sample_period=DT)
        self.core.autotune = machine
        self.core.set_course(course, 0)
        self.x = LOADED.initial_state(course)
        self.k = 0
        self.rows: list = []  # (t, heading, rate, order, phase)

    def step(self) -> float:
        t = self.k * DT
        position, velocity = LOADED.joint_state(t, self.x)
        heading, rate, rudder = float(position[0]), float(velocity[0]), float(position[1])
        command = self.core.state(self.k * int(round(DT * NS)), heading, rate, rudder=rudder).command
        self.rows.append((t, heading, rate, command, self.core.autotune.phase))
        self.x = LOADED.step(t, self.x, (command,))
        self.k += 1
        return command

    def until(self, cond, t_max: float = 5000.0) -> None:
        end = self.k + int(t_max / DT)
        while not cond() and self.k < end:
            self.step()
        assert cond(), f"not reached in {t_max} s: phase {self.core.autotune.phase}"

    def pd(self, gains: PDGains, i: int) -> float:
        """Eq. 4 for the record's state ``i``, closed form (a stepped setpoint)."""
        _, heading, rate, _, _ = self.rows[i]
        error = float(wrap_to_pi(heading - self.core.setpoint))
        return min(max(-gains.kp * error - gains.kd * rate, -LOADED.steering_limit), LOADED.steering_limit)


def started(sea: Sea) -> Sea:
    sea.step()  # engaged: the core has its heading
    assert sea.core.start_autotune() is None
    return sea


def test_it_steadies_then_sails_the_a_b_law_about_the_course_in_force():
    sea = started(Sea(Autotune(LOADED.params, SHORT, DT, job=tuned_to(NEW))))
    sea.until(lambda: sea.core.autotune.phase not in (Phase.STEADYING, Phase.ZIGZAG))
    zig = [(h, u) for _, h, _, u, ph in sea.rows if ph is Phase.ZIGZAG]
    deviations = np.array([float(wrap_to_pi(h - 45.0 * DEG)) for h, _ in zig])
    orders = np.array([u for _, u in zig])
    assert set(np.round(orders / DEG, 9)) == {10.0, -10.0}  # the law's +-a, nothing else
    flips = np.flatnonzero(np.diff(np.sign(orders)))
    assert len(flips) == SHORT.reversals
    for i in flips:  # each reversal when the heading has turned b from the course in force, to the side of the rudder
        assert abs(deviations[i + 1]) >= 10.0 * DEG and np.sign(deviations[i + 1]) == np.sign(orders[i])
    assert len(sea.core.autotune.job.records[0].heading) == len(zig) + 1  # the zigzag's, to the state that ended it


def test_the_old_gains_steer_the_course_in_force_while_the_worker_runs():
    held = HeldExecutor()
    sea = started(Sea(Autotune(LOADED.params, SHORT, DT, executor=held, job=tuned_to(NEW))))
    sea.until(lambda: sea.core.autotune.phase is Phase.IDENTIFYING)
    first = sea.k
    for _ in range(3000):  # 300 s with the worker busy
        sea.step()
    assert sea.core.autotune.phase is Phase.IDENTIFYING and sea.core.gains == OLD
    assert all(sea.rows[i][3] == sea.pd(OLD, i) for i in range(first, sea.k))
    held.release()
    sea.until(lambda: sea.core.autotune.phase is Phase.DONE)
    assert sea.core.gains == NEW and sea.core.autotune.result.gains == NEW


@pytest.mark.parametrize("off_course_deg, blend_time", [(0.0, 30.0), (2.0, 3.0)])
def test_the_switch_moves_the_order_by_at_most_the_tolerance_at_any_state(off_course_deg, blend_time):
    """Closed form: eq. 4 is linear in the gains, so at each state the blend's share is s_k = (u_k - pd_old) / (pd_new - pd_old),
    and (s_k - s_k-1) |pd_new - pd_old| is what the switch adds to the order there."""
    settings = AutotuneSettings(reversals=3, blend_time=blend_time)
    held = HeldExecutor()
    sea = started(Sea(Autotune(LOADED.params, settings, DT, executor=held, job=tuned_to(NEW))))
    sea.until(lambda: sea.core.autotune.phase is Phase.IDENTIFYING)
    sea.until(lambda: abs(wrap_to_pi(sea.rows[-1][1] - 45.0 * DEG)) <= 0.05 * DEG and abs(sea.rows[-1][2]) <= 0.001 * DEG)
    if off_course_deg:  # the result arrives with the ship off course: the tolerance, not the blend time, paces the switch
        sea.core.set_course((45.0 - off_course_deg) * DEG, sea.k * int(DT * NS))
    held.release()
    sea.until(lambda: sea.core.autotune.phase is Phase.DONE)
    idx = [i for i, row in enumerate(sea.rows) if row[4] is Phase.SWITCHING or (row[4] is Phase.DONE and sea.rows[i - 1][4] is Phase.SWITCHING)]
    s_prev, jumps = 0.0, []
    for i in idx:
        old, new = sea.pd(OLD, i), sea.pd(NEW, i)
        s = 1.0 if sea.rows[i][4] is Phase.DONE else (sea.rows[i][3] - old) / (new - old)
        jumps.append((s - s_prev) * abs(new - old))
        assert s >= s_prev - 1e-9
        s_prev = s
    assert s_prev == 1.0 and max(jumps) <= settings.bump_tolerance * (1 + 1e-6)
    assert len(idx) * DT >= blend_time - DT / 2
    assert sea.core.autotune.result.bump == pytest.approx(max(jumps), abs=1e-9)
    if off_course_deg:
        assert len(idx) * DT > 2 * blend_time  # off course the tolerance slowed it down


def test_a_refused_fit_keeps_the_old_gains_and_says_why():
    sea = started(Sea(Autotune(LOADED.params, SHORT, DT, job=refusing("too_noisy"))))
    sea.until(lambda: not sea.core.autotune.active)
    status = sea.core.autotune.status
    assert status.phase is Phase.REFUSED and status.result.reason == "too_noisy" and "old gains kept" in status.detail
    assert sea.core.gains == OLD and status.result.gains == OLD
    sea.step()
    assert sea.rows[-1][3] == sea.pd(OLD, len(sea.rows) - 1)


def test_a_record_that_cannot_support_the_model_is_refused_by_the_real_job():
    vessel = load_vessel("ore_carrier_loaded", VesselContext(seed=1, yaw_disturbance=YawDisturbance(std=0.03 * DEG, correlation_time=20.0)))
    machine = Autotune(vessel.params, SHORT, DT)
    core = AutopilotCore(OLD, vessel.steering_limit, sample_period=DT)
    core.autotune = machine
    core.set_course(0.0, 0)
    x = vessel.initial_state(0.0)
    for k in range(40000):
        position, velocity = vessel.joint_state(k * DT, x)
        command = core.state(k * int(DT * NS), float(position[0]), float(velocity[0]), rudder=float(position[1])).command
        if k == 0:
            assert core.start_autotune() is None
        if not machine.active:
            break
        x = vessel.step(k * DT, x, (command,))
    assert machine.phase is Phase.REFUSED and machine.result.reason == "too_noisy", machine.result  # three times paper 1's r_d
    assert core.gains == OLD


def test_an_abort_puts_the_old_gains_back_at_once_and_stops_the_worker():
    sea = started(Sea(Autotune(LOADED.params, SHORT, DT, job=tuned_to(NEW))))
    sea.until(lambda: sea.core.autotune.phase is Phase.ZIGZAG)
    sea.until(lambda: abs(sea.rows[-1][3]) == 10.0 * DEG and abs(wrap_to_pi(sea.rows[-1][1] - 45.0 * DEG)) > 5.0 * DEG)
    sea.core.abort_autotune("abort ordered")
    sea.step()
    assert sea.core.autotune.phase is Phase.ABORTED and sea.core.autotune.result.reason == "abort ordered"
    assert sea.rows[-1][3] == sea.pd(OLD, len(sea.rows) - 1) and sea.core.gains == OLD
    # a worker already running stops at its next generation (this one waits for the cancel, for at most a minute)
    def waiting_job(record, known, settings, progress):
        if progress.cancel.wait(60.0):
            raise Cancelled()
        return tuned_to(NEW)(record, known, settings, progress)

    with Recording(1) as pool:
        sea = started(Sea(Autotune(LOADED.params, SHORT, DT, executor=pool, job=waiting_job)))
        sea.until(lambda: sea.core.autotune.phase is Phase.IDENTIFYING)
        sea.core.abort_autotune("abort ordered")
        assert sea.core.autotune.phase is Phase.ABORTED
        with pytest.raises(Cancelled):
            pool.futures[0].result(timeout=120)
    sea.step()
    assert sea.core.autotune.phase is Phase.ABORTED and sea.core.gains == OLD


def test_a_course_order_aborts_the_zigzag_but_the_tuning_steers_the_new_course():
    sea = started(Sea(Autotune(LOADED.params, SHORT, DT, job=tuned_to(NEW))))
    sea.until(lambda: sea.core.autotune.phase is Phase.ZIGZAG)
    sea.core.set_course(50.0 * DEG, sea.k * int(DT * NS))
    assert sea.core.autotune.phase is Phase.ABORTED and "ordered during the zigzag" in sea.core.autotune.result.reason
    held = HeldExecutor()
    sea = started(Sea(Autotune(LOADED.params, SHORT, DT, executor=held, job=tuned_to(NEW))))
    sea.until(lambda: sea.core.autotune.phase is Phase.IDENTIFYING)
    sea.core.set_course(50.0 * DEG, sea.k * int(DT * NS))
    sea.step()
    assert sea.core.autotune.phase is Phase.IDENTIFYING and sea.rows[-1][3] == sea.pd(OLD, len(sea.rows) - 1)


def test_gains_set_by_hand_abort_it():
    sea = started(Sea(Autotune(LOADED.params, SHORT, DT, job=tuned_to(NEW))))
    sea.core.reconfigure(PDGains(kp=10.0, kd=500.0), sea.core.config)
    assert sea.core.autotune.phase is Phase.ABORTED and sea.core.autotune.result.reason == "gains set by hand"


def test_the_panel_warns_while_it_runs_announces_each_phase_and_clears_with_the_outcome():
    held = HeldExecutor()
    sea = started(Sea(Autotune(LOADED.params, SHORT, DT, executor=held, job=tuned_to(NEW))))
    announced = []
    while sea.core.autotune.active or sea.core.panel.is_active(AlarmName.AUTOTUNE):
        sea.step()
        if held.jobs and sea.core.autotune.phase is Phase.IDENTIFYING and sea.k % 100 == 0:
            held.release()
        announced += [(a.level, a.message) for a in sea.core.panel.due(sea.k * DT) if a.name.endswith("/autotune")]
    words = [m.split(":")[0].split(" ")[0] for lvl, m in announced if lvl == Level.WARN]
    for phase in ("steadying", "zigzag", "identifying", "switching"):
        assert phase in words
    assert announced[-1][0] == Level.OK and announced[-1][1].startswith("done: kp 11")
    assert not sea.core.panel.is_active(AlarmName.OFF_HEADING)  # the zigzag is off heading on purpose


def test_it_is_not_started_without_a_course_in_force_gains_or_a_tunable_vessel():
    core = AutopilotCore(OLD, LOADED.steering_limit, sample_period=DT)
    assert "no model" in core.start_autotune()
    core.autotune = Autotune(LOADED.params, SHORT, DT)
    assert "not engaged" in core.start_autotune()
    core.gains = None
    assert "no valid gains" in core.start_autotune()


def test_the_tuning_model_is_the_identified_one_in_the_vessels_own_units():
    p = LOADED.params
    params = tuning_params(load_vessel("ore_carrier").params, Nomoto(p.K, p.T1, p.T2, p.T3))
    assert params.K == pytest.approx(p.K, rel=1e-12) and params.T1 == pytest.approx(p.T1, rel=1e-12)
    assert params.T3 == pytest.approx(p.T3, rel=1e-12) and params.steering == p.steering
    with pytest.raises(IdentificationRefused) as refused:
        tuning_params(p, Nomoto(p.K, p.T1, p.T2, -5.0))
    assert refused.value.reason == "not_tunable"


def test_the_measured_disturbance_is_the_residuals_std_and_correlation():
    """A Nomoto response plus a first-order Gauss-Markov yaw rate of known std and correlation time (seeded)."""
    rng = np.random.default_rng(4)
    model, dt, n, tau, std = Nomoto(0.075, 380.0, 19.0, 43.0), 0.1, 20000, 20.0, 0.01 * DEG
    rudder = np.repeat(rng.choice([-0.17, 0.17], n // 2000), 2000)
    a = math.exp(-dt / tau)
    noise = np.zeros(n)
    w = rng.normal(0.0, std * math.sqrt(1 - a * a), n)
    for k in range(1, n):
        noise[k] = a * noise[k - 1] + w[k]
    r, psi = simulate_nomoto(dt, rudder, model)
    d = measured_disturbance(ManoeuvreRecord(dt, psi, r + noise, rudder), model)
    assert d.std == pytest.approx(np.std(noise), rel=0.05) and d.correlation_time == pytest.approx(tau, rel=0.15)


def test_settings_load_from_a_mapping_in_degrees():
    s = load(AutotuneSettings, {"zigzag_rudder_deg": 20.0, "reversals": 5, "course_changes_deg": [10.0, 30.0]}, "autotune")
    assert s.zigzag.rudder == pytest.approx(20 * DEG) and s.course_changes == pytest.approx((10 * DEG, 30 * DEG))
    with pytest.raises(ConfigError, match="reversals"):
        load(AutotuneSettings, {"reversals": 2}, "autotune")


@pytest.fixture(scope="module")
def loaded_trials():
    """The loaded ore carrier autotuned from the shipped gains (3 reversals), and the shipped gains on the same change."""
    return sea_trial(LOADED, load_gains("default"), SHORT), sea_trial(LOADED, load_gains("default"))


def test_on_the_loaded_ship_the_autotune_identifies_her_and_switches_without_a_bump(loaded_trials):
    tuned, _ = loaded_trials
    result = tuned.result
    assert result.phase is Phase.DONE and tuned.gains == result.tuned.gains != OLD
    m, p = result.tuned.fit.model, LOADED.params
    assert m.K == pytest.approx(p.K, rel=0.01) and m.T == pytest.approx(p.T1 + p.T2 - p.T3, rel=0.01)
    assert not result.tuned.disturbed  # calm water: the tuning model is calm
    assert result.bump <= SHORT.bump_tolerance


def test_on_the_loaded_ship_the_next_30_deg_change_costs_less_j_than_the_shipped_gains_and_meets_every_constraint(loaded_trials):
    tuned, shipped = loaded_trials
    assert all(constraints_met(LOADED, tuned.change, 30 * DEG).values()), tuned.change.as_dict_deg()
    assert tuned.change.energy_loss < shipped.change.energy_loss
    assert tuned.change.rise_time <= 100.0 and tuned.change.settling_time <= 240.0


def test_a_thread_worker_identifies_and_tunes_the_real_model():
    """The node's set-up: identification and the RCGA in a thread (a short RCGA: the path, not the optimum)."""
    settings = AutotuneSettings(reversals=3, generations=10)
    with Recording(1) as pool:
        sea = started(Sea(Autotune(LOADED.params, settings, DT, executor=pool)))
        sea.until(lambda: sea.core.autotune.phase is Phase.IDENTIFYING)
        tuned = pool.futures[0].result(timeout=120)
    sea.until(lambda: not sea.core.autotune.active)
    assert sea.core.autotune.phase is Phase.DONE and sea.core.gains == tuned.gains != OLD
    assert tuned.fit.model.K == pytest.approx(LOADED.params.K, rel=0.01)


def test_a_record_with_missing_states_is_refused():
    sea = started(Sea(Autotune(LOADED.params, SHORT, DT, job=tuned_to(NEW))))
    sea.until(lambda: sea.core.autotune.phase is Phase.ZIGZAG)
    sea.k += 1  # a state the autopilot never saw (the plant steps on: a live reader held back past its queue)
    sea.until(lambda: not sea.core.autotune.active)
    result = sea.core.autotune.result
    assert result.phase is Phase.REFUSED and result.reason == "incomplete" and "1 states missing" in result.message
    assert sea.core.gains == OLD and not sea.core.autotune.job.records  # never fitted


def test_the_nodes_reversals_range_is_the_settings():
    from ship_autopilot.node import REVERSALS
    from ship_base.config import bounds

    assert bounds(AutotuneSettings, "reversals")[:2] == REVERSALS
