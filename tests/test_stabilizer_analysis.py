"""Frequency-domain closed loop of the stabilized cruise ship (roll_stabilizer.analysis) and the
orderings of paper 2 that follow from it without a seed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ship_bridge.reproduce import roll, roll_cases as rp
from ship_bridge.reproduce import roll_loop as rl
from roll_stabilizer.analysis import closed_loop_matrix, closed_loop_poles, closed_loop_rao, controller_response, spectral_rms
from roll_stabilizer.config import DesignMethod, load_stabilizer_config
from ship_sim.cruise.model import linear_model, rao
from ship_sim.cruise.params import WavesConfig
from ship_sim.cruise.waves import ittc_spectrum

BASE = load_stabilizer_config("default")
BEAM = math.pi / 2


@pytest.fixture(scope="module")
def ship23():
    return rl.build_ship(23.0, None, 0)


def _fwlqr(actuators=("fin", "pod"), peak=0.39, gain=10.0):
    return rp._fw(rp._config(BASE, actuators=actuators), peak, gain)


def test_controller_response_equals_the_controller_as_a_state_space_system(ship23):
    # independent algebra: xi' = (A_xi - B_u K_xi) xi + (B_x - B_u K_x) x, u = -K_xi xi - K_x x
    c = rp._design(_fwlqr(), ship23).controller
    assert c.n_states > 0
    w = np.array([0.05, 0.3, 0.39, 1.7])
    a = c.A_xi - c.B_xi_u @ c.K_xi
    b = c.B_xi_x - c.B_xi_u @ c.K_x
    direct = np.array([c.K_x + c.K_xi @ np.linalg.solve(1j * wi * np.eye(c.n_states) - a, b) for wi in w])
    np.testing.assert_allclose(controller_response(c, w), direct, rtol=1e-10, atol=1e-12)


def test_controller_response_of_a_plain_lqr_is_its_gain(ship23):
    c = rp._design(rp._config(BASE, method=DesignMethod.LQR.value, actuators=("fin", "pod")), ship23).controller
    assert c.n_states == 0
    np.testing.assert_array_equal(controller_response(c, np.array([0.2, 0.9])), np.broadcast_to(c.K_x, (2, 2, 8)))


def _random_controller(rng, k=3):
    """A controller with filter states driven by the command too (B_xi_u != 0), unlike any W2 = rho design."""
    from roll_stabilizer.controller import FwLqrController

    a = rng.normal(size=(k, k)) - 3.0 * np.eye(k)
    return FwLqrController(K_x=rng.normal(size=(2, 8)), K_xi=rng.normal(size=(2, k)), A_xi=a, B_xi_x=rng.normal(size=(k, 8)),
                           B_xi_u=rng.normal(size=(k, 2)), limits=np.array([1.0, 1.0]), sample_period=0.1)


def test_controller_response_with_command_driven_filters():
    rng = np.random.default_rng(7)
    c = _random_controller(rng)
    w = np.array([0.1, 0.7, 2.3])
    a = c.A_xi - c.B_xi_u @ c.K_xi
    b = c.B_xi_x - c.B_xi_u @ c.K_x
    direct = np.array([c.K_x + c.K_xi @ np.linalg.solve(1j * wi * np.eye(c.n_states) - a, b) for wi in w])
    np.testing.assert_allclose(controller_response(c, w), direct, rtol=1e-10, atol=1e-12)


def test_closed_loop_poles_are_roots_of_the_loop_determinant():
    """det(sI - A + B K(s)) = 0 at every closed-loop pole that is not a pole of K(s) itself."""
    rng = np.random.default_rng(11)
    c = _random_controller(rng)
    A = rng.normal(size=(8, 8))
    B = rng.normal(size=(8, 2))
    poles = closed_loop_poles(A, B, c)
    assert poles.shape == (8 + c.n_states,)
    for s in poles:
        k = np.linalg.solve(np.eye(2) + c.K_xi @ np.linalg.solve(s * np.eye(c.n_states) - c.A_xi, c.B_xi_u),
                            c.K_x + c.K_xi @ np.linalg.solve(s * np.eye(c.n_states) - c.A_xi, c.B_xi_x))
        m = s * np.eye(8) - A + B @ k
        assert abs(np.linalg.det(m)) < 1e-6 * np.prod(np.linalg.norm(m, axis=1))


def test_closed_loop_poles_of_a_fwlqr_design_are_its_design_poles(ship23):
    d = rp._design(_fwlqr(), ship23)
    lm = linear_model(ship23.model, d.design_frequency)
    got = np.sort_complex(closed_loop_poles(lm.A, lm.B, d.controller))
    np.testing.assert_allclose(got, np.sort_complex(d.gain.closed_loop_poles), rtol=1e-8, atol=1e-10)


def _frozen_closed_loop_roll(model, controller, omega0):
    """Roll per metre of wave at omega0 from the constant-coefficient model frozen at omega0 (eqs. 17-19)."""
    lm = linear_model(model, omega0)
    n, k = 8, controller.n_states
    closed = closed_loop_matrix(lm.A, lm.B, controller)  # checked on its own through closed_loop_poles
    force = np.zeros(n + k, dtype=complex)
    force[:n] = lm.E @ model.db.excitation(np.array([omega0]), BEAM)[0]
    return np.linalg.solve(1j * omega0 * np.eye(n + k) - closed, force)[3]


@pytest.mark.parametrize("speed, pod_wd, method", [(23.0, None, "fwlqr"), (23.0, None, "lqr"), (7.0, 0.8, "fwlqr")])
def test_closed_loop_rao_equals_the_frozen_state_space_at_its_own_frequency(speed, pod_wd, method):
    """At w0 the frequency-dependent loop is the eqs. 17-19 model frozen at w0: they must agree exactly (beam seas)."""
    ship = rl.build_ship(speed, None, 0, pod_natural_frequency=pod_wd)
    cfg = _fwlqr() if method == "fwlqr" else rp._config(BASE, method=DesignMethod.LQR.value, actuators=("fin", "pod"))
    c = rp._design(cfg, ship).controller
    for w0 in (0.2, 0.3, 0.65, 1.2):
        got = closed_loop_rao(ship.model, c, np.array([w0]), BEAM)[0, 1]
        assert got == pytest.approx(_frozen_closed_loop_roll(ship.model, c, w0), rel=1e-9)


def test_a_zero_gain_gives_the_plant_rao(ship23):
    import dataclasses

    c = rp._design(_fwlqr(), ship23).controller
    zero = dataclasses.replace(c, K_x=0 * c.K_x, K_xi=0 * c.K_xi)
    w = np.linspace(0.2, 1.5, 7)
    np.testing.assert_allclose(closed_loop_rao(ship23.model, zero, w, BEAM), rao(ship23.model, w, BEAM), rtol=1e-12, atol=1e-15)


def test_closed_loop_rao_matches_the_time_domain_plant_in_small_regular_waves():
    # 0.1 m at 0.3 rad/s keeps fins and pods far inside their limits: the loop is linear
    waves = WavesConfig(kind="regular", amplitude=0.1, frequency=0.3, direction=BEAM)
    ship = rl.build_ship(23.0, waves, 0)
    d = rp._design(_fwlqr(), ship)
    tr = rl.simulate(ship, d.controller, switch_on=0.0, t_end=600.0)
    assert np.max(np.abs(tr.fin)) < math.radians(19.0) and np.max(np.abs(tr.pod)) < math.radians(4.5)
    td = rl.amplitude(tr, (400.0, 600.0)) / waves.amplitude
    fd = abs(closed_loop_rao(ship.model, d.controller, np.array([0.3]), BEAM)[0, 1])
    off = abs(rao(ship.model, np.array([0.3]), BEAM)[0, 1])
    assert fd < 0.2 * off  # the stabilizer does something, so the comparison is not 0 = 0
    assert td == pytest.approx(fd, rel=0.03)


def test_spectral_rms_of_a_unit_response_is_the_sea_height():
    w = np.linspace(0.05, 6.0, 20000)
    s = ittc_spectrum(3.25, 16.0)(w)
    assert spectral_rms(np.ones_like(w), s, w) == pytest.approx(3.25 / 4.0, rel=2e-3)  # Hs = 4 sigma


def test_closed_loop_poles_of_an_lqr_are_eig_a_minus_bk(ship23):
    d = rp._design(rp._config(BASE, method=DesignMethod.LQR.value, actuators=("fin", "pod")), ship23)
    lm = linear_model(ship23.model, d.design_frequency)
    got = np.sort_complex(closed_loop_poles(lm.A, lm.B, d.controller))
    np.testing.assert_allclose(got, np.sort_complex(np.linalg.eigvals(lm.A - lm.B @ d.controller.K_x)), rtol=1e-9)
    assert np.all(got.real < 0)


def test_a_gain_for_the_catalogue_pod_is_destabilised_by_a_slow_pod():
    """Table 5's mechanism: the fixed gain (omega_d 3 rad/s) on a pod slowed to 0.2 rad/s is unstable."""
    cfg = _fwlqr(actuators=("pod",))
    fixed = rp._design(cfg, rl.build_ship(7.0, None, 0))

    def slowest(omega_d):
        lm = linear_model(rl.build_ship(7.0, None, 0, pod_natural_frequency=omega_d).model, fixed.design_frequency)
        return np.max(closed_loop_poles(lm.A, lm.B, fixed.controller).real)

    assert slowest(3.0) < 0.0 and slowest(0.8) < 0.0
    assert slowest(0.2) > 0.0
    # redesigning for the slow pod restores stability (an LQR that knows its actuator)
    slow = rl.build_ship(7.0, None, 0, pod_natural_frequency=0.2)
    d = rp._design(cfg, slow)
    lm = linear_model(slow.model, d.design_frequency)
    assert np.max(closed_loop_poles(lm.A, lm.B, d.controller).real) < 0.0


def test_expected_orderings_of_the_irregular_sea(ship23):
    """Seed-free: in SS5 with T0 16 s, FW-LQR (wave-peak weight) beats LQR and the other three weightings."""
    sea = rp.Sea(3.25, 16.0, "ss5")
    roll_peak = rp.roll_spectrum_peak(ship23, sea.hs, sea.t0)
    assert roll_peak == pytest.approx(0.3, abs=0.02)  # the paper's regular-wave frequency is its roll-spectrum peak
    cases = {"lqr": rp._config(BASE, method=DesignMethod.LQR.value, actuators=("fin", "pod")),
             "nominal": _fwlqr(peak=None), "roll_peak": _fwlqr(peak=roll_peak), "wave_peak": _fwlqr(peak=sea.peak),
             "wave_peak_low": _fwlqr(peak=sea.peak, gain=3.0)}
    expected = {}
    for name, cfg in cases.items():
        d = rp._design(cfg, ship23)
        expected[name] = rp.expected_reduction(ship23, d.controller, sea, d.design_frequency)
    assert expected["wave_peak"] == max(expected.values())
    assert expected["wave_peak"] > expected["lqr"] + 5.0
    assert 60.0 < expected["lqr"] < expected["wave_peak"] < 95.0


def test_expected_reduction_is_nan_for_an_unstable_loop():
    fixed = rp._design(_fwlqr(actuators=("pod",)), rl.build_ship(7.0, None, 0))
    slow = rl.build_ship(7.0, None, 0, pod_natural_frequency=0.2)
    assert math.isnan(rp.expected_reduction(slow, fixed.controller, rp.Sea(3.25, 16.0, "ss5"), fixed.design_frequency))


def test_ordering_checks_can_fail():
    rows = [dict(speed_kn=s, actuators=a, reduction_pct=v) for s, a, v in
            [(23.0, "fin", 90.0), (23.0, "pod", 89.0), (23.0, "fin+pod", 94.0), (7.0, "fin", 20.0), (7.0, "pod", 17.0), (7.0, "fin+pod", 31.0)]]
    assert rp.regular_orderings(rows) == {"23kn_finpod_fin_pod": True, "7kn_finpod_pod_fin": False}


def _pod_row(omega_d, rate, per_seed):
    return dict(omega_d_rad_s=omega_d, fixed_max_pod_rate_deg_s=rate, fixed_reduction_pct=float(np.mean(per_seed)),
                fixed_reduction_per_seed_pct=per_seed)


def test_table5_verdicts_are_decided_on_the_papers_pods_and_beyond_the_spread():
    seeds = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    rows = [_pod_row(3.0, 12.0, list(30 + seeds)), _pod_row(2.0, 8.0, list(25 + seeds)), _pod_row(0.8, 3.0, list(20 + seeds)),
            _pod_row(0.4, 1.6, list(9 + seeds)), _pod_row(0.2, 0.7, list(-7 + seeds))]
    assert rp.pod_rate_orderings(rows) == dict(rises_with_rate=True, slowest_makes_roll_worse=False, slowest_rate_deg_s=1.6,
                                               extra_slowest_makes_roll_worse=True, extra_slowest_rate_deg_s=0.7)
    rows[3] = _pod_row(0.4, 1.6, list(-1.0 + 3 * seeds))  # -1 % with a spread of 5: decides nothing
    assert rp.pod_rate_orderings(rows)["slowest_makes_roll_worse"] is None
    rows[3] = _pod_row(0.4, 1.6, list(-9.0 + seeds))  # the paper's own slowest pod, clearly worse
    assert rp.pod_rate_orderings(rows[:4])["slowest_makes_roll_worse"] is True and "extra_slowest_rate_deg_s" not in rp.pod_rate_orderings(rows[:4])
    rows[:3] = [_pod_row(3.0, 1.4, list(-11 + seeds)), _pod_row(2.0, 3.0, list(8 + seeds)), _pod_row(0.8, 7.7, list(25 + seeds))]
    rows[3] = _pod_row(0.4, 11.6, list(31 + seeds))  # the paper's own numbers: rises with rate, the slowest worse
    assert rp.pod_rate_orderings(rows[:4]) == dict(rises_with_rate=True, slowest_makes_roll_worse=True, slowest_rate_deg_s=1.4)


def test_seeds_must_be_positive():
    with pytest.raises(SystemExit):
        roll.main(["--seeds", "0", "--no-figures"])


def test_sea_waves_are_beam_ittc():
    w = rp.Sea(3.25, 16.0, "x").waves()
    assert str(getattr(w.kind, "value", w.kind)) == "irregular"
    assert (w.significant_height, w.modal_period, w.direction) == (3.25, 16.0, pytest.approx(BEAM))


def _hold(ship, u, steps=8000):
    x = ship.initial_state()
    for k in range(steps):
        x = ship.step(0.1 * k, x, np.asarray(u, dtype=float))
    return x


def test_steady_turn_matches_the_time_domain_plant():
    from roll_stabilizer.analysis import steady_turn
    from ship_base.config import load
    from ship_sim.cruise.params import CruiseShipParams
    from ship_sim.cruise.vessel import build_cruise_ship

    ship = rl.build_ship(23.0, None, 0)
    turn = steady_turn(linear_model(ship.model, ship.model.db.omega_min).A, math.radians(20.0 / 60.0))
    assert turn["heel"] < 0.0 < turn["pod"]  # a starboard turn heels the ship outward, to port
    # the nonlinear plant held on that pod angle settles to the same turn and heel
    x = _hold(ship, [0.0, turn["pod"]])
    assert math.degrees(x[2]) * 60.0 == pytest.approx(20.0, rel=0.01)
    assert x[3] == pytest.approx(turn["heel"], rel=0.01)
    # with fins free to go to 40 deg, fin_to_hold and pod_upright turn the ship upright at the same rate
    data, where = rl._vessel_data(None)
    data["fins"] = {**data["fins"], "angle_limit_deg": 40.0}
    wide = build_cruise_ship(load(CruiseShipParams, {**data, "speed_kn": 23.0}, where), 0, None)
    assert turn["fin_to_hold"] > math.radians(20.0)  # more than the paper's fins can give
    x = _hold(wide, [turn["fin_to_hold"], turn["pod_upright"]])
    assert math.degrees(x[2]) * 60.0 == pytest.approx(20.0, rel=0.02)
    assert abs(x[3]) < 0.05 * abs(turn["heel"])
