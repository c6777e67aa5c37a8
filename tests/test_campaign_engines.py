"""Wave headings from following to head seas, and the two engines of a campaign case giving one result."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ship_base.units import DEG
from ship_sim.cruise.hydro import load_database
from ship_sim.cruise.params import WavesConfig
from ship_sim.cruise.waves import encounter_frequency, realise

DB = Path(__file__).resolve().parents[1] / "config" / "hydro" / "cruise_ship_v1.npz"
U23 = 23.0 * 1852.0 / 3600.0  # m/s


@pytest.fixture(scope="module")
def dbs():
    return load_database(DB, symmetric_headings=False), load_database(DB)


def test_following_and_head_seas_come_from_symmetry_with_zero_excitation(dbs):
    raw, full = dbs
    assert np.degrees(raw.directions).round(9).tolist() == [30.0, 60.0, 90.0, 120.0, 150.0]
    assert np.degrees(full.directions).round(9).tolist() == [0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0]
    assert full.provenance["symmetric_headings_deg"] == [0.0, 180.0] and full.provenance["mesh"]["symmetry"] == "xOz"
    w = np.linspace(raw.omega_min, raw.omega_max, 301)
    assert not np.any(full.excitation(w, 0.0)) and not np.any(full.excitation(w, math.pi))
    # between the last computed direction and head seas the excitation goes linearly to zero
    np.testing.assert_allclose(full.excitation(w, 165 * DEG), 0.5 * raw.excitation(w, 150 * DEG), rtol=1e-12)
    with pytest.raises(ValueError, match="outside the database directions"):
        raw.excitation(w, 10 * DEG)


def test_the_directions_the_file_holds_are_bit_identical_and_so_is_a_beam_sea(dbs):
    raw, full = dbs
    w = np.linspace(raw.omega_min, raw.omega_max, 777)
    for deg in (30.0, 47.5, 60.0, 90.0, 120.0, 150.0):
        assert np.array_equal(raw.excitation(w, deg * DEG), full.excitation(w, deg * DEG)), deg
    beam = WavesConfig(kind="irregular", significant_height=3.25, modal_period=16.0, direction=90 * DEG)
    a, b = realise(beam, raw, U23, 7), realise(beam, full, U23, 7)
    t = np.linspace(0.0, 400.0, 4001)
    assert np.array_equal(a.force(t), b.force(t)) and np.array_equal(a.elevation(t), b.elevation(t))


def test_following_seas_meet_encounter_frequencies_below_the_database_and_the_plant_takes_them(dbs):
    """At 23 kn in quartering seas from astern (30 deg) part of the sea is met at |w_e| < 0.1 rad/s (the database's
    lowest): the excitation is taken at the wave frequency (inside the database) and the time-domain plant's radiation
    is its fitted memory state space (K(0) = 0 by construction), so those components stay, as slow forcing."""
    from ship_bridge.reproduce.roll_loop import build_ship, simulate

    _, full = dbs
    quartering = WavesConfig(kind="irregular", significant_height=3.25, modal_period=9.7, direction=30 * DEG)
    field = realise(quartering, full, U23, 3)
    we = np.abs(encounter_frequency(field.wave_omega, U23, 30 * DEG))
    assert np.count_nonzero(we < full.omega_min) > 0 and np.all((field.wave_omega >= full.omega_min) & (field.wave_omega <= full.omega_max))
    assert np.all(np.isfinite(field.force(np.linspace(0, 300, 301))))
    trace = simulate(build_ship(23.0, quartering, 3), None, switch_on=0.0, t_end=100.0)
    assert np.all(np.isfinite(trace.roll)) and 0.2 * DEG < np.max(np.abs(trace.roll)) < 20 * DEG


def _case(engine: str, stabilizer: bool, duration: float = 30.0):
    from ship_base.config import read_yaml, resolve
    from ship_bridge.campaign.grid import Case

    design = dict(read_yaml(resolve("bridge", "stabilizer"))) if stabilizer else None
    return Case(campaign="t", scenario="cruise_bridge_ss5", engine=engine, speed_kn=23.0, significant_height=3.25, modal_period=16.0,
                heading=60 * DEG, seed=4, design="fwlqr" if stabilizer else "none", stabilizer=design, gains="cruise_pod",
                duration=duration, window_start=5.0)


@pytest.mark.graph
def test_the_fast_engine_is_the_graph_on_a_short_case(tmp_path, module_domain):
    """30 s in quartering seas, autopilot and stabilizer (both on the pods), through bringup and in-process: the same
    states to 1e-9 rad (the graph adds only message plumbing)."""
    from ship_bridge.campaign.engines import metrics, run_fast, run_graph

    graph, fast = run_graph(_case("graph", True), tmp_path, module_domain), run_fast(_case("fast", True), tmp_path)
    np.testing.assert_array_equal(graph.t, fast.t)
    for name in ("roll", "heading", "fin", "pod"):
        np.testing.assert_allclose(getattr(graph, name), getattr(fast, name), rtol=0, atol=1e-9, err_msg=name)
    assert np.max(np.abs(fast.roll)) > 0.1 * DEG and np.max(np.abs(fast.fin)) > 1.0 * DEG  # a case where there is something to match
    m_graph, m_fast = metrics(_case("graph", True), graph), metrics(_case("fast", True), fast)
    assert m_graph == pytest.approx(m_fast, rel=1e-9, abs=1e-9)
