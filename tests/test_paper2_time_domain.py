"""Paper 2's experiments run our way (time domain: saturation, quadratic roll damping), pinned on a few cases.

``scripts/reproduce.py roll`` runs everything (10 seas per irregular case, about 2 min); here the same
functions run the cases that a change to the plant, the actuators or the designs moves first: Table 3
at steady state (1,200 s of regular waves) and seed 1 of the irregular sea. The numbers are
deterministic (seeded phases); the tolerance, 0.5 points of reduction, covers BLAS and solver
differences between machines. The paper's value sits beside each pin.
"""

from __future__ import annotations

import pytest

from roll_stabilizer.config import load_stabilizer_config
from ship_bridge.reproduce import roll_cases as rp
from ship_bridge.reproduce import roll_loop as rl

TOL = 0.5  # points of reduction

#: Table 3 at steady state (roll amplitude reduction, %): (speed kn, actuators) -> (ours, paper)
REGULAR = {(23.0, ("fin",)): (85.1, 76.7), (23.0, ("pod",)): (85.0, 47.7), (7.0, ("pod",)): (11.1, 38.3), (7.0, ("fin", "pod")): (25.5, 52.3)}
#: SS5 T0 16 s at 23 kn, fins and pods, seed 1 (roll RMS reduction 200-400 s, %): case -> (ours, paper)
IRREGULAR_SEED_1 = {"lqr": (64.8, 67.5), "wave_peak": (73.2, 80.2)}


@pytest.fixture(scope="module")
def base():
    return load_stabilizer_config("default")


@pytest.mark.parametrize("speed", [23.0, 7.0])
def test_table3_at_steady_state_is_pinned(base, speed):
    ship = rl.build_ship(speed, rp.regular_waves(), 0)
    off = rl.amplitude(rl.simulate(ship, None, base.switch_on_time, rp.REGULAR_T_END), rp.REGULAR_WINDOW)
    for (s, acts), (ours, paper) in REGULAR.items():
        if s != speed:
            continue
        assert rp.PAPER_REGULAR[(s, acts)] == paper
        d = rp.lqr_design(base, ship, acts)
        on = rl.amplitude(rl.simulate(ship, d.controller, base.switch_on_time, rp.REGULAR_T_END), rp.REGULAR_WINDOW)
        assert rl.reduction(on, off) == pytest.approx(ours, abs=TOL), f"{speed} kn {acts} (paper {paper})"


def test_irregular_sea_seed_1_is_pinned_and_fwlqr_beats_lqr(base):
    sea = rp.Sea(3.25, 16.0, "SS5 T0 16 s")
    _, designs, _ = rp.irregular_designs(base, sea, low_gain=3.0)
    ship = rl.build_ship(23.0, sea.waves(), 1)
    off = rl.rms(rl.simulate(ship, None, base.switch_on_time), rp.IRREGULAR_WINDOW)
    got = {}
    for case, (ours, paper) in IRREGULAR_SEED_1.items():
        on = rl.rms(rl.simulate(ship, designs[case].controller, base.switch_on_time), rp.IRREGULAR_WINDOW)
        got[case] = rl.reduction(on, off)
        assert got[case] == pytest.approx(ours, abs=TOL), f"{case} (paper {paper})"
    assert got["wave_peak"] > got["lqr"]
    assert {"lqr": rp.PAPER_IRREGULAR["lqr"], "wave_peak": rp.PAPER_WEIGHTING["wave_peak"]} == {k: v[1] for k, v in IRREGULAR_SEED_1.items()}
