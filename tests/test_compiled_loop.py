"""The numba-compiled closed loop of the tuner against its numpy reference (``compiled=False``).

The compiled kernels perform the reference's floating-point operations in the same order, so
trajectories, metrics and F must agree bit for bit (``array_equal``), and a seeded GA must take
the same path. The one documented exception: for a single gain pair numpy sums the time means
pairwise, the kernel in time order (J to 1e-15 relative).
"""

import os
import subprocess
import sys

import numpy as np
import pytest

from ship_autopilot import compiled, tuning
from ship_autopilot.closed_loop import simulate, simulate_course_changes
from ship_autopilot.metrics import step_metrics
from ship_autopilot.objective import TuningProblem, evaluate
from ship_autopilot.pd import load_gains
from ship_autopilot.reference import DEG_PER_MIN, TurnRateReference
from ship_sim.yaw_disturbance import YawDisturbance
from ship_sim.vessel import VesselContext, load_vessel

VESSEL = load_vessel("ore_carrier")
FIELDS = ("heading", "yaw_rate", "rudder", "rudder_command")
METRICS = ("overshoot", "rise_time", "settling_time", "steady_state_error", "energy_loss", "heading_cost", "penalty", "F")


def _gain_sets(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Log-uniform gains from sluggish to chattering (kp 1..1000, T_d 3..100 s), plus the shipped designs."""
    rng = np.random.default_rng(seed)
    kp = 10.0 ** rng.uniform(0.0, 3.0, n)
    kd = kp * 10.0 ** rng.uniform(0.5, 2.0, n)
    shipped = [load_gains(name) for name in ("default", "energy_30", "heading_30")]
    return np.concatenate([kp, [g.kp for g in shipped]]), np.concatenate([kd, [g.kd for g in shipped]])


def _assert_same_trajectory(a, b) -> None:
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.shape == y.shape
        assert np.array_equal(x, y), f"{f}: max difference {np.max(np.abs(x - y))}"


@pytest.mark.parametrize("changes_deg", [[30.0], [5.0, -20.0, 90.0, 170.0]])
def test_course_change_trajectories_are_the_reference_bit_for_bit(changes_deg):
    kp, kd = _gain_sets(20, seed=1)
    changes = np.radians(changes_deg)
    a = simulate_course_changes(VESSEL, kp, kd, changes, 300.0)
    b = simulate_course_changes(VESSEL, kp, kd, changes, 300.0, compiled=False)
    _assert_same_trajectory(a, b)
    if 90.0 in changes_deg:  # the servo's rate knee was crossed, so the exact-stage branch ran too
        step = np.abs(np.diff(a.rudder, axis=-1))
        assert np.any(step > 0.99 * VESSEL.params.steering.rate_limit * VESSEL.params.sample_period)


def test_wrapped_error_reference_model_and_disturbance_are_the_reference_bit_for_bit():
    kp, kd = _gain_sets(6, seed=2)
    # 3.0 -> -3.0 rad: the error passes pi, so the wrap branch runs for the whole population
    sp = [(0.0, 3.0), (150.0, -3.0)]
    _assert_same_trajectory(simulate(VESSEL, kp, kd, sp, 300.0, initial_heading=0.2),
                            simulate(VESSEL, kp, kd, sp, 300.0, initial_heading=0.2, compiled=False))
    ref = TurnRateReference(max_rate=60.0 * DEG_PER_MIN, time_constant=20.0)
    changes = np.radians([10.0, -60.0])
    _assert_same_trajectory(simulate_course_changes(VESSEL, kp, kd, changes, 300.0, ref),
                            simulate_course_changes(VESSEL, kp, kd, changes, 300.0, ref, compiled=False))
    noisy = load_vessel("ore_carrier", VesselContext(seed=4, yaw_disturbance=YawDisturbance(std=np.radians(0.05), correlation_time=20.0, components=40)))
    a = simulate_course_changes(noisy, kp, kd, changes, 300.0)
    _assert_same_trajectory(a, simulate_course_changes(noisy, kp, kd, changes, 300.0, compiled=False))
    assert not np.array_equal(a.heading, simulate_course_changes(VESSEL, kp, kd, changes, 300.0).heading)  # r_d acted


PROBLEMS = {
    "30 deg energy": dict(course_changes=(np.radians(30.0),)),
    "7 changes, sum, margin": dict(course_changes=tuple(np.radians([5.0, 10.0, 20.0, 30.0, 50.0, 70.0, 90.0])), time_margin=0.5),
    "worst of -40, 80 deg": dict(course_changes=tuple(np.radians([-40.0, 80.0])), aggregate="worst", duration=350.0),
    "heading, reference model, 0-100 % rise": dict(course_changes=tuple(np.radians([15.0, 45.0])), objective="heading",
                                                   reference=TurnRateReference(max_rate=60.0 * DEG_PER_MIN, time_constant=20.0),
                                                   rise_low=0.0, rise_high=1.0, settling_band=0.05),
    # a half turn either way (|change| within 1e-9 rad of pi: the record decides the direction) and -175 deg,
    # where the diverging member goes the other way round
    "half turns either way, heading": dict(course_changes=(np.pi - 5e-10, -(np.pi - 5e-10), np.radians(-175.0)),
                                           objective="heading", aggregate="worst", duration=500.0),
}


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_evaluation_is_the_reference_bit_for_bit(name):
    prob = TuningProblem(VESSEL, **PROBLEMS[name])
    kp, kd = _gain_sets(24, seed=3)
    # a NaN gain (diverged run) and a destabilising one: both take the fixed stand-in metrics
    kp, kd = np.append(kp, [np.nan, -50.0]), np.append(kd, [500.0, -5000.0])
    a = evaluate(prob, kp, kd)
    b = evaluate(prob, kp, kd, compiled=False)
    for f in METRICS:
        assert np.array_equal(getattr(a, f), getattr(b, f)), f"{f}: {getattr(a, f)} vs {getattr(b, f)}"
    assert a.overshoot[0, -2] == np.pi and a.F[-2] >= 1e6  # the NaN member: stand-in metrics, F above any finite run
    assert np.any(a.penalty > 0.0)
    if prob.objective == "energy":  # feasible members too (the shipped designs), so both sides of every constraint ran
        assert np.any(a.feasible())
    # two members: numpy still sums the time means in time order, so still the same bits
    a2, b2 = evaluate(prob, kp[:2], kd[:2]), evaluate(prob, kp[:2], kd[:2], compiled=False)
    for f in METRICS:
        assert np.array_equal(getattr(a2, f), getattr(b2, f)), f


def test_half_turns_are_measured_both_ways_in_the_population():
    # the evaluation test above runs both directions of the half turn, and the other-way-round case
    prob = TuningProblem(VESSEL, **PROBLEMS["half turns either way, heading"])
    kp, kd = _gain_sets(24, seed=3)
    # the same population: the NaN member keeps the reference from wrapping the error, which steers the others
    kp, kd = np.append(kp, [np.nan, -50.0]), np.append(kd, [500.0, -5000.0])
    tr = simulate_course_changes(VESSEL, kp, kd, prob.changes, prob.duration, compiled=False)
    p = VESSEL.params
    turns = [step_metrics(tr.t, tr.heading[i, ~np.isnan(kp)], tr.yaw_rate[i, ~np.isnan(kp)], tr.rudder[i, ~np.isnan(kp)],
                          0.0, c, 0.0, p.time_scale, p.energy_loss).turn for i, c in enumerate(prob.changes)]
    assert np.any(turns[0] > 0.0) and np.any(turns[0] < 0.0)
    assert np.any(turns[2] > 0.0) and np.any(turns[2] < 0.0)  # -175 deg, but the diverging member went to starboard


def test_unwrap_correction_is_numpys():
    # the kernel unwraps the heading sample by sample: steps below, at and beyond half a turn, and exactly +-pi
    rng = np.random.default_rng(5)
    steps = rng.uniform(-4.0 * np.pi, 4.0 * np.pi, 400)
    heading = np.concatenate([[0.3], 0.3 + np.cumsum(steps), [0.0, np.pi, 0.0, -np.pi, 2.0 * np.pi, -np.pi, 3.0 * np.pi]])
    unwrapped, correction = [heading[0]], 0.0
    for k in range(1, heading.size):
        correction += compiled._unwrap_step(heading[k] - heading[k - 1])
        unwrapped.append(heading[k] + correction)
    assert np.any(np.abs(np.diff(heading)) == np.pi) and np.any(np.abs(np.diff(heading)) > np.pi)
    assert np.array_equal(np.array(unwrapped), np.unwrap(heading))


def test_single_gain_pair_differs_only_in_the_summation_order_of_the_means():
    prob = TuningProblem(VESSEL, **PROBLEMS["7 changes, sum, margin"])
    g = load_gains("default")
    a = evaluate(prob, [g.kp], [g.kd])
    b = evaluate(prob, [g.kp], [g.kd], compiled=False)
    for f in ("overshoot", "rise_time", "settling_time", "penalty"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    np.testing.assert_allclose(a.energy_loss, b.energy_loss, rtol=1e-14, atol=0)
    np.testing.assert_allclose(a.heading_cost, b.heading_cost, rtol=1e-14, atol=0)
    np.testing.assert_allclose(a.steady_state_error, b.steady_state_error, rtol=0, atol=1e-15)
    np.testing.assert_allclose(a.F, b.F, rtol=1e-14, atol=0)


@pytest.mark.parametrize("variant", ["improved", "paper"])
def test_seeded_ga_takes_the_same_path_on_both_paths(variant):
    prob = TuningProblem(VESSEL, (np.radians(30.0),), duration=300.0)
    a = tuning.tune(prob, np.random.default_rng(7), variant, population=10, generations=6)
    b = tuning.tune(prob, np.random.default_rng(7), variant, population=10, generations=6, compiled=False)
    assert (a.kp, a.kd, a.F) == (b.kp, b.kd, b.F)
    assert np.array_equal(a.run.history, b.run.history)
    assert np.array_equal(a.run.mean_history, b.run.mean_history)  # every generation's population, not only the best
    assert a.run.history[-1] < a.run.history[0]  # the run did search


def _python(code: str, **env: str) -> subprocess.CompletedProcess:
    environ = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")} | env
    return subprocess.run([sys.executable, "-c", code], env=environ, capture_output=True, text=True, timeout=300)


@pytest.mark.graph
def test_import_survives_a_cache_directory_that_cannot_be_written():
    # NUMBA_CACHE_DIR under a file cannot be created: numba falls back to the next location (in the tree)
    r = _python("from ship_autopilot import compiled; print(compiled.CACHED)", NUMBA_CACHE_DIR="/dev/null/numba-cache")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True"]


@pytest.mark.graph
def test_import_and_kernels_work_with_no_cache_location_at_all():
    # only the user-provided location is allowed, and none is given: no writable cache anywhere
    code = ("import math; from ship_autopilot import compiled; "
            "print(compiled.CACHED, compiled._wrap(4.0) == (4.0 + math.pi) % (2 * math.pi) - math.pi)")
    r = _python(code, NUMBA_CACHE_LOCATOR_CLASSES="UserProvidedCacheLocator")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["False", "True"]
