"""Tuning objective of paper 1 (eqs. 7-9) on the closed loop, and the fast closed-loop path."""

import numpy as np
import pytest

from ship_autopilot import rcga, tuning
from ship_autopilot.closed_loop import simulate, simulate_course_changes, simulate_stepwise
from ship_autopilot.objective import OVERSHOOT_ZERO, TuningProblem, evaluate, penalty, time_limits
from ship_autopilot.pd import load_gains
from ship_sim.vessel import load_vessel

VESSEL = load_vessel("ore_carrier")
C30 = (np.radians(30.0),)


def test_fast_loop_matches_plant_step():
    kp, kd = np.array([16.1, 300.0, 2.0]), np.array([712.6, 9000.0, 50.0])
    sp = [(0.0, np.radians(30.0)), (40.0, np.radians(-20.0))]
    a = simulate(VESSEL, kp, kd, sp, 80.0, initial_heading=0.1)
    b = simulate_stepwise(VESSEL, kp, kd, sp, 80.0, initial_heading=0.1)
    for f in ("heading", "yaw_rate", "rudder"):
        assert np.allclose(getattr(a, f), getattr(b, f), rtol=0, atol=1e-9)
    c = simulate_course_changes(VESSEL, kp, kd, np.radians([30.0, -20.0]), 80.0)
    d = simulate_stepwise(VESSEL, kp, kd, [(0.0, np.radians(-20.0))], 80.0)
    assert c.heading.shape == (2, 3, 801)
    assert np.allclose(c.heading[1], d.heading, atol=1e-9)


def test_penalty_only_for_violations():
    assert penalty(np.array([0.0]), np.array([99.0]), np.array([200.0]))[0] == 0.0
    # 1 deg overshoot: w1 * 1^2 ; 10 s late rise: w2 * 10^2
    assert penalty(np.array([np.radians(1.0)]), np.array([99.0]), np.array([200.0]))[0] == pytest.approx(1e50, rel=1e-4)
    assert penalty(np.array([0.0]), np.array([110.0]), np.array([250.0]))[0] == pytest.approx(1e30 * (100 + 100))


def test_bad_problem_input():
    with pytest.raises(ValueError, match="course change of 0"):
        TuningProblem(VESSEL, (0.0,))
    with pytest.raises(ValueError, match="course change of 0"):
        TuningProblem(VESSEL, (np.radians(30.0), 0.0))
    with pytest.raises(ValueError, match="unknown objective"):
        TuningProblem(VESSEL, C30, objective="fuel")
    with pytest.raises(ValueError, match="unknown aggregate"):
        TuningProblem(VESSEL, C30, aggregate="mean")
    with pytest.raises(ValueError, match="settling limit"):
        TuningProblem(VESSEL, C30, duration=100.0)


def test_nan_gains_get_a_finite_penalty():
    prob = TuningProblem(VESSEL, C30, duration=300.0)
    ev = evaluate(prob, np.array([np.nan, 16.1]), np.array([700.0, 712.6]))
    assert np.all(np.isfinite(ev.F))
    assert ev.F[0] > 1e40 > ev.F[1]


def test_energy_design_beats_heading_design_with_constraints_met():
    prob = TuningProblem(VESSEL, C30)
    e, h = load_gains("energy_30"), load_gains("heading_30")
    ev = evaluate(prob, np.array([e.kp, h.kp]), np.array([e.kd, h.kd]))
    assert ev.feasible()[0] and not ev.feasible()[1]
    assert ev.overshoot[0, 0] <= OVERSHOOT_ZERO < np.radians(0.5) < ev.overshoot[0, 1]  # overshoot only heading-only
    assert ev.energy_loss[0, 0] < ev.energy_loss[0, 1]


def test_all_changes_gains_meet_every_constraint_5_to_90():
    changes = tuple(np.radians(np.arange(5.0, 91.0, 5.0)))
    prob = TuningProblem(VESSEL, changes)
    g = load_gains("energy_5_90")
    ev = evaluate(prob, np.array([g.kp]), np.array([g.kd]))
    assert ev.feasible(overshoot_tol=np.radians(0.01))[0]


def test_time_limits_grow_beyond_30_deg():
    rise, settle = time_limits(VESSEL, np.radians([10.0, 30.0, 90.0]))
    assert rise[0] == rise[1] == 100.0 and settle[1] == 240.0
    r_max = VESSEL.params.K * VESSEL.params.steering.angle_limit
    assert rise[2] == pytest.approx(100.0 + np.radians(60.0) / r_max)


def test_short_seeded_run_finds_known_optimum_of_a_1d_slice():
    # heading-only objective on kd with kp fixed: a smooth slice; its optimum by dense scan
    prob = TuningProblem(VESSEL, C30, objective="heading", duration=300.0)
    kp = 500.0
    kds = np.linspace(8000.0, 24000.0, 33)
    scan = evaluate(prob, np.full(kds.size, kp), kds).F
    f = tuning.make_objective(prob)
    r = rcga.minimize(lambda X: f(np.column_stack([np.full(len(X), kp), X[:, 0]])), [8000.0], [24000.0],
                      np.random.default_rng(3), rcga.RCGAConfig(population=12, generations=12))
    assert r.F <= scan.min() * (1 + 1e-3)
    assert abs(r.x[0] - kds[np.argmin(scan)]) <= 1000.0


def test_log_coding_stays_in_the_paper_box_and_inverts():
    c = tuning.CODINGS["log_kd_td"]
    rng = np.random.default_rng(5)
    U = c.lower + rng.random((2000, 2)) * (c.upper - c.lower)
    U = np.vstack([U, c.lower, c.upper, [c.upper[0], c.lower[1]]])  # corners too
    kp, kd = c.decode(U)
    lo, hi = tuning.BOUNDS
    assert np.all((kp >= lo[0]) & (kp <= hi[0]) & (kd >= lo[1]) & (kd <= hi[1]))
    assert np.all(kd >= kp * (1 - 1e-12))  # T_d = kd / kp >= 1 s
    inner = kd > 1.0
    assert np.allclose(c.encode(kp[inner], kd[inner]), U[inner], atol=1e-9)
    assert np.allclose(c.decode(c.encode(9.2108, 430.74)), ([9.2108], [430.74]))
    with pytest.raises(ValueError, match="outside the log coding"):
        c.encode(np.array([10.0]), np.array([5.0]))  # T_d = 0.5 s
    with pytest.raises(ValueError, match="outside the log coding"):
        c.encode(np.array([0.0]), np.array([5.0]))


def test_objective_decodes_the_coding():
    prob = TuningProblem(VESSEL, C30, duration=300.0)
    c = tuning.CODINGS["log_kd_td"]
    U = c.encode(np.array([9.2, 30.0]), np.array([430.0, 1200.0]))
    direct = evaluate(prob, np.array([9.2, 30.0]), np.array([430.0, 1200.0])).F
    assert np.allclose(tuning.make_objective(prob, "log_kd_td")(U), direct, rtol=1e-12)
    with pytest.raises(ValueError, match="unknown coding"):
        tuning.make_objective(prob, "polar")
    with pytest.raises(ValueError, match="unknown RCGA variant"):
        tuning.tune(prob, np.random.default_rng(0), variant="fast")


def test_time_margin_tightens_the_limits():
    g = (np.array([9.2108]), np.array([430.74]))  # rise time 99.996 s on 0 -> 30 deg
    plain = evaluate(TuningProblem(VESSEL, C30), *g)
    tight = evaluate(TuningProblem(VESSEL, C30, time_margin=0.5), *g)
    assert plain.feasible()[0] and not tight.feasible()[0]
    assert tight.rise_limit[0] == pytest.approx(99.5)
    with pytest.raises(ValueError, match="time_margin"):
        TuningProblem(VESSEL, C30, time_margin=-1.0)


def test_improved_variant_finds_the_wedge_tip_the_paper_variant_misses():
    # 0 -> 30 deg energy problem; DE and CMA-ES reach F = 0.534928 with 5050 evaluations
    # (scripts/bench_tuning.py); here a third of that budget, one seed
    prob = TuningProblem(VESSEL, C30)
    best_known = 0.534928
    improved = tuning.tune(prob, np.random.default_rng(0), "improved", population=50, generations=30)
    paper = tuning.tune(prob, np.random.default_rng(0), "paper", population=50, generations=30)
    assert improved.evaluation.feasible()[0]
    assert best_known * (1 - 1e-4) <= improved.F <= best_known * 1.01
    assert improved.F < paper.F
    assert improved.kd / improved.kp == pytest.approx(46.8, abs=1.0)  # the tip of the wedge T_d ~ 40..47 s


def test_default_gains_meet_every_constraint_for_every_degree_5_to_90():
    prob = TuningProblem(VESSEL, tuple(np.radians(np.arange(5.0, 90.5, 1.0))))
    g = load_gains("default")
    ev = evaluate(prob, np.array([g.kp]), np.array([g.kd]))
    assert ev.feasible(overshoot_tol=np.radians(0.01))[0]
    assert np.min(ev.rise_limit - ev.rise_time[:, 0]) > 0.4  # the 0.5 s design margin, less interpolation between tuned changes


def test_period_map_matches_plant_step_through_the_servo_rate_knee():
    # log-uniform gains around the tuned designs; a 90 deg change saturates the servo rate and
    # crosses its knee (|delta_ref - delta| = rate T_E) many times, where the fast loop falls back
    rng = np.random.default_rng(11)
    kp = 10.0 ** rng.uniform(0.5, 2.5, 12)
    kd = kp * 10.0 ** rng.uniform(1.0, 1.8, 12)
    a = simulate(VESSEL, kp, kd, [(0.0, np.radians(90.0))], 300.0)
    b = simulate_stepwise(VESSEL, kp, kd, [(0.0, np.radians(90.0))], 300.0)
    assert np.allclose(a.heading, b.heading, rtol=0, atol=1e-9)
    assert np.allclose(a.rudder, b.rudder, rtol=0, atol=1e-9)
    assert np.ptp(np.diff(b.rudder, axis=-1)) > 0.9 * 2 * VESSEL.params.steering.rate_limit * VESSEL.params.sample_period  # on the rate limit both ways
