"""The heel / wave-roll split used by ``scripts/reproduce.py bridge`` (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ship_bridge.reproduce.bridge import roll_rms, split_heel


def test_split_heel_separates_a_turning_heel_from_wave_roll():
    t = np.arange(0.0, 400.0, 0.1)
    heel = math.radians(2.0) * 0.5 * (np.tanh((t - 130.0) / 30.0) - np.tanh((t - 250.0) / 30.0))  # a slow 120 s turn
    wave = math.radians(0.5) * np.sin(0.39 * t + 0.3)  # the bridge sea's wave peak
    got_heel, got_wave = split_heel(t, heel + wave)
    inner = (t > 30.0) & (t < 370.0)  # away from filtfilt's end effects
    assert np.sqrt(np.mean((got_wave - wave)[inner] ** 2)) < 0.05 * np.sqrt(np.mean(wave**2))
    assert np.max(np.abs(got_heel - heel)[inner]) < 0.05 * np.max(heel)
    np.testing.assert_allclose(got_heel + got_wave, heel + wave, atol=1e-15)


def test_split_heel_passes_roll_at_resonance_as_wave_roll():
    t = np.arange(0.0, 400.0, 0.1)
    roll = np.sin(0.29 * t)
    _, wave = split_heel(t, roll)
    inner = (t > 50.0) & (t < 350.0)
    assert roll_rms(t[inner], wave[inner]) == pytest.approx(roll_rms(t[inner], roll[inner]), rel=0.06)


def test_roll_rms_in_degrees_over_a_window():
    t = np.arange(0.0, 100.0, 0.1)
    roll = np.where(t < 50.0, 0.0, math.radians(1.0))
    assert roll_rms(t, roll, (50.0, 100.0)) == pytest.approx(1.0)
    assert roll_rms(t, roll) == pytest.approx(math.sqrt(0.5))


def test_the_bridge_turn_needs_more_fin_than_the_fins_have():
    import yaml

    from ship_base.config import resolve
    from ship_bridge.reproduce.bridge import turn_budget

    b = turn_budget(yaml.safe_load(resolve("cruise_bridge_ss5", "scenarios").read_text()))
    assert b["rate_deg_min"] == pytest.approx(20.0)
    assert -1.0 < b["heel_deg"] < -0.7  # outward heel of a starboard turn at 23 kn
    assert b["fin_to_hold_deg"] > b["fin_limit_deg"] == pytest.approx(20.0)
