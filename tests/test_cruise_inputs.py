"""Cruise-ship plant: waves, database checks and bad input."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from scipy.integrate import quad

from ship_base.config import ConfigError, load
from ship_sim.cruise.hydro import FrequencyRangeError, HydroDatabaseError, load_database
from ship_sim.cruise.model import build_model, linear_model
from ship_sim.cruise.params import CruiseShipParams
from ship_sim.cruise.vessel import build_cruise_ship
from ship_sim.vessel import read_vessel_file
from ship_sim.cruise.params import WavesConfig
from ship_sim.cruise.waves import encounter_frequency, ittc_spectrum, ittc_tail_fraction, realise

DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def data():
    _, _, _, d = read_vessel_file("cruise_ship")
    return d


@pytest.fixture(scope="module")
def params(data):
    return load(CruiseShipParams, data, "cruise_ship.yaml")


@pytest.fixture(scope="module")
def db(params):
    return load_database(params.database_path, hull_hash=params.hull.geometry_hash)


def test_ittc_spectrum_variance():
    hs, t0 = 3.25, 9.7
    s = ittc_spectrum(hs, t0)
    total = quad(s, 1e-3, 50.0, limit=200)[0]
    assert total == pytest.approx(hs**2 / 16, rel=1e-4)
    # peak at the modal frequency
    w = np.linspace(0.3, 1.5, 2001)
    assert w[np.argmax(s(w))] == pytest.approx(2 * math.pi / t0, abs=1e-3)
    # closed-form tail against the integral
    assert ittc_tail_fraction(t0, 0.1, 2.0) == pytest.approx(1 - quad(s, 0.1, 2.0)[0] / (hs**2 / 16), abs=1e-6)


def test_realised_sea_variance_and_elevation(db):
    cfg = WavesConfig(kind="irregular", significant_height=3.25, modal_period=9.7, components=400)
    sea = realise(cfg, db, speed=0.0, seed=5)
    expected = 3.25**2 / 16 * (1 - ittc_tail_fraction(9.7, db.omega_min, db.omega_max))
    assert sea.elevation.variance == pytest.approx(expected, rel=0.03)
    t = np.arange(0.0, 20000.0, 0.5)
    assert np.var(sea.elevation(t)) == pytest.approx(expected, rel=0.08)


def test_waves_seeded_and_encounter(db):
    cfg = WavesConfig(kind="irregular")
    a, b, c = (realise(cfg, db, 11.8, s) for s in (1, 1, 2))
    t = np.linspace(0, 100, 11)
    np.testing.assert_array_equal(a.elevation(t), b.elevation(t))
    np.testing.assert_array_equal(a.force(t), b.force(t))
    assert not np.allclose(a.elevation(t), c.elevation(t))
    w = np.array([0.3, 0.6])
    np.testing.assert_allclose(encounter_frequency(w, 11.8, 0.5 * math.pi), w, atol=1e-12)
    np.testing.assert_allclose(encounter_frequency(w, 11.8, math.pi), w + w**2 * 11.8 / 9.81)
    # regular beam wave: force is |X| cos(w t + arg X)
    reg = realise(WavesConfig(kind="regular", amplitude=1.0, frequency=0.3), db, 11.8, 0)
    x = db.excitation(np.array([0.3]), 0.5 * math.pi)[0]
    assert reg.force(2.0)[1] == pytest.approx(abs(x[1]) * math.cos(0.6 + np.angle(x[1])))
    assert reg.elevation(2.0) == pytest.approx(math.cos(0.6))


def test_database_missing(params, tmp_path):
    with pytest.raises(HydroDatabaseError, match="not found"):
        load_database(tmp_path / "nope.npz")


def test_database_truncated(params, tmp_path):
    src = params.database_path
    bad = tmp_path / "truncated.npz"
    bad.write_bytes(src.read_bytes()[: src.stat().st_size // 2])
    with pytest.raises(HydroDatabaseError, match="unreadable or truncated"):
        load_database(bad)


def test_database_other_hull(data, tmp_path):
    other = copy.deepcopy(data)
    other["hull"]["beam_m"] = 32.0
    with pytest.raises(HydroDatabaseError, match="computed for hull .* but the vessel's hull is"):
        build_cruise_ship(load(CruiseShipParams, other, "other.yaml"), seed=0)


def test_database_not_a_database(tmp_path):
    bad = tmp_path / "x.npz"
    np.savez(bad, omega=np.arange(3.0))
    with pytest.raises(HydroDatabaseError, match="missing"):
        load_database(bad)


@pytest.mark.parametrize(
    "block, key, value, match",
    [
        ("hull", "gm_m", -0.5, "gm_m: expected a positive metacentric height"),
        ("fins", "area_m2", 0.0, "area_m2: expected a positive fin area"),
        ("pods", "damping_ratio", 0.0, "damping_ratio: expected a positive response damping ratio"),
        ("pods", "damping_ratio", -0.3, "damping_ratio"),
        ("pods", "natural_frequency_rad_s", 0.0, "natural_frequency_rad_s"),
        ("fins", "time_constant_s", 0.0, "time_constant_s"),
    ],
)
def test_non_physical_parameters(data, block, key, value, match):
    bad = copy.deepcopy(data)
    bad[block][key] = value
    with pytest.raises(ConfigError, match=match):
        load(CruiseShipParams, bad, "cruise_ship.yaml")


def test_unknown_key_and_wave_kind(data):
    bad = copy.deepcopy(data)
    bad["fins"]["colour"] = "red"
    with pytest.raises(ConfigError, match="unknown key 'colour'"):
        load(CruiseShipParams, bad, "cruise_ship.yaml")
    with pytest.raises(ConfigError, match="kind: expected one of"):
        load(WavesConfig, {"kind": "tsunami"}, "scenario.waves")


def test_frequency_outside_database(params, db):
    with pytest.raises(FrequencyRangeError, match="outside the hydrodynamic database range"):
        realise(WavesConfig(kind="regular", frequency=3.0), db, 11.8, 0)
    with pytest.raises(FrequencyRangeError, match="outside the hydrodynamic database range"):
        db.a(0.05)
    model = build_model(params, db)
    with pytest.raises(FrequencyRangeError, match="nominal-plant frequency"):
        linear_model(model, 2.5)
    computed = load_database(db.source, symmetric_headings=False)  # the solver's directions only, 30..150 deg
    with pytest.raises(FrequencyRangeError, match="wave direction 175.0 deg is outside the database directions"):
        computed.excitation(np.array([0.5]), 175 * DEG)
    with pytest.raises(FrequencyRangeError, match="wave direction"):
        db.excitation(np.array([0.5]), 181 * DEG)  # the loaded database reaches 180 by symmetry, not beyond
