"""Paper 2's tables as we reproduce them, pinned: the linear closed loop's numbers (seed-free, seconds to compute).

The time-domain columns (10 seas, saturation, 400 s each) take minutes and live in
``scripts/reproduce.py roll`` (a few of them are pinned in ``tests/test_paper2_time_domain.py``);
what they gave is in docs/roll_stabilizer.md. The linear expectation
is what moves first when the model or a design changes, so a change to the hull, the actuators or
the design code shows here. Tolerance: 0.5 points of roll reduction (the numbers are deterministic;
the margin covers BLAS and solver differences between machines). The paper's value sits beside each
pin, so that a run that moves towards it or away from it is visible in the diff of this file.
"""

from __future__ import annotations

import pytest

from roll_stabilizer.config import load_stabilizer_config
from ship_bridge.reproduce import roll_cases as rp
from ship_bridge.reproduce import roll_loop as rl

TOL = 0.5  # points of roll RMS reduction


@pytest.fixture(scope="module")
def base():
    return load_stabilizer_config("default")


# Table 3, LQR in 1 m regular beam waves at 0.3 rad/s: (speed kn, actuators) -> (ours, linear, %), paper's
TABLE3 = {
    (23.0, ("fin",)): (84.1, 76.7), (23.0, ("pod",)): (83.8, 47.7), (23.0, ("fin", "pod")): (91.2, 90.1),
    (7.0, ("fin",)): (32.0, 25.6), (7.0, ("pod",)): (74.7, 38.3), (7.0, ("fin", "pod")): (75.6, 52.3),
}


@pytest.mark.parametrize("speed", [23.0, 7.0])
def test_table3_linear_reductions_are_pinned(base, speed):
    got = rp.expected_table3(base, rl.build_ship(speed, None, 0))
    for acts, value in got.items():
        ours, paper = TABLE3[(speed, acts)]
        assert rp.PAPER_REGULAR[(speed, acts)] == paper
        assert value == pytest.approx(ours, abs=TOL), f"{speed} kn {acts}: {value:.1f} % (pinned {ours}, paper {paper})"


# Irregular beam seas of sea state 5 at 23 kn, fins and pods: case -> (ours, linear expectation, %) at T0 16 s and
# at T0 9.7 s; the paper's (its one sea).
IRREGULAR = {
    "lqr": (61.9, -15.8, 67.5),
    "nominal": (68.7, -25.4, 73.2),
    "roll_peak": (68.3, 18.1, 76.5),
    "wave_peak": (74.3, 13.7, 80.2),
    "wave_peak_low": (55.9, -8.1, 73.3),
}


@pytest.mark.parametrize("column, t0", [(0, 16.0), (1, 9.7)])
def test_irregular_sea_expectations_are_pinned_and_order_as_the_paper_at_t0_16(base, column, t0):
    sea = rp.Sea(3.25, t0, f"SS5 T0 {t0}")
    ship, designs, _ = rp.irregular_designs(base, sea, low_gain=3.0)
    got = rp.expected_reductions(ship, designs, sea)
    for name, value in got.items():
        assert value == pytest.approx(IRREGULAR[name][column], abs=TOL), f"T0 {t0} s, {name}: {value:.1f} %"
    paper = {**rp.PAPER_WEIGHTING, "lqr": rp.PAPER_IRREGULAR["lqr"]}
    assert {name: v[2] for name, v in IRREGULAR.items()} == paper
    if t0 == 16.0:  # the paper's claims in the linear loop: FW-LQR beats LQR, the wave-peak weight is the best of four
        assert got["wave_peak"] > got["lqr"]
        assert all(got["wave_peak"] > got[o] for o in ("nominal", "roll_peak", "wave_peak_low"))


def test_the_nominal_plant_is_at_0_30_rad_s_where_the_papers_is_at_0_18(base):
    """Eq. 27's SVD choice on our hull at 23 kn (fins and pods); the paper's 0.18 rad/s is a known gap."""
    d = rp._design(rp._config(base, actuators=("fin", "pod")), rl.build_ship(23.0, None, 0))
    assert d.design_frequency == pytest.approx(0.30, abs=0.01)
