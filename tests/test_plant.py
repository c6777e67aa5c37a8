"""The plant's transition without ROS: initial, transition and observe (ship_sim.plant)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from ship_sim.arbitration import command_vector
from ship_sim.plant import PlantModel, initial, observe, transition
from ship_sim.position import Current, position_rate, step_position


@dataclass
class Turning:
    """A vessel turning at a constant rate ``r`` [rad/s] with a sway ``v`` [m/s]; it counts its joint_state calls."""

    r: float = 0.0
    v: float = 0.0
    sample_period: float = 0.1
    joint_names: tuple = ("sway", "yaw")
    command_names: tuple = ("rudder",)
    calls: list = field(default_factory=list)

    def initial_state(self, heading: float = 0.0) -> np.ndarray:
        return np.array([heading])

    def step(self, t: float, x: np.ndarray, u) -> np.ndarray:
        return x + self.r * self.sample_period

    def joint_state(self, t: float, x: np.ndarray, u=None):
        self.calls.append(t)
        return np.array([0.0, x[0]]), np.array([self.v, self.r])


def run(model: PlantModel, n: int, heading: float = 0.0, start=(0.0, 0.0)):
    states = [initial(model, heading, start)]
    for _ in range(n):
        states.append(transition(model, states[-1], (0.0,)))
    return states


def test_a_full_turn_is_published_compass_wrapped_while_the_model_keeps_it_unwrapped():
    model = PlantModel(Turning(r=math.radians(10.0)), 0.0)
    states = run(model, 400)  # 40 s at 10 deg/s: 400 deg
    psi = np.array([s.position[1] for s in states])
    seen = [observe(model, s) for s in states]
    assert psi[-1] == pytest.approx(math.radians(400.0))
    assert all(0.0 <= o.heading < 2 * math.pi and o.position[1] == o.heading for o in seen)
    np.testing.assert_array_equal([o.heading for o in seen], psi % (2 * math.pi))
    assert seen[-1].heading == pytest.approx(math.radians(40.0))


def test_a_current_moves_a_ship_without_speed_by_its_closed_form():
    current = Current(speed=1.5, direction=math.radians(120.0))
    model = PlantModel(Turning(), 0.0, current)
    states = run(model, 50, start=(100.0, -20.0))  # 5 s
    t = 50 * 0.1
    north, east = states[-1].north_east
    assert north == pytest.approx(100.0 + t * 1.5 * math.cos(math.radians(120.0)), abs=1e-12)
    assert east == pytest.approx(-20.0 + t * 1.5 * math.sin(math.radians(120.0)), abs=1e-12)
    o = observe(model, states[-1])
    assert (o.north, o.east) == (north, east)
    assert (o.north_dot, o.east_dot) == pytest.approx(current.velocity, abs=1e-15)


def test_one_period_is_the_vessels_step_then_the_trapezoid_between_its_two_ends(ore_carrier):
    model = PlantModel(ore_carrier, 7.0, Current(speed=0.6, direction=math.radians(30.0)))
    start = initial(model, math.radians(20.0), (5.0, 6.0))
    end = transition(model, start, (math.radians(10.0),))
    x = ore_carrier.step(0.0, start.x, (math.radians(10.0),))
    np.testing.assert_array_equal(end.x, x)
    assert end.t_ns == 100_000_000 and end.u == (math.radians(10.0),)
    position, velocity = ore_carrier.joint_state(0.1, x, end.u)
    np.testing.assert_array_equal(end.position, position)
    np.testing.assert_array_equal(end.velocity, velocity)
    expected = step_position(np.array([5.0, 6.0]), (math.radians(20.0), 0.0), (float(position[0]), 0.0), 7.0, 0.1, model.current)
    np.testing.assert_array_equal(end.north_east, expected)
    o = observe(model, end)
    assert (o.north_dot, o.east_dot) == tuple(float(v) for v in position_rate(float(position[0]), 7.0, 0.0, model.current))
    assert (o.heading, o.yaw_rate, o.sway) == (float(position[0]), float(velocity[0]), 0.0)


def test_sway_moves_the_ship_to_starboard_of_its_heading():
    model = PlantModel(Turning(v=0.5), 10.0)  # heading north, sway to starboard: east
    o = observe(model, run(model, 10)[-1])
    assert (o.north, o.east) == pytest.approx((10.0, 0.5))
    assert (o.north_dot, o.east_dot, o.sway) == pytest.approx((10.0, 0.5, 0.5))


def test_the_vessels_joints_are_computed_once_per_state():
    vessel = Turning(r=0.01)
    model = PlantModel(vessel, 5.0)
    states = run(model, 20)
    for s in states:
        observe(model, s)
        observe(model, s)
    assert vessel.calls == pytest.approx([k * 0.1 for k in range(21)])


def test_contributions_to_one_actuator_add_up_and_an_actuator_nobody_names_gets_zero():
    assert command_vector([{"pod": 0.3}, {"fin": 0.1, "pod": -0.05}], ("fin", "pod", "rudder")) == (0.1, pytest.approx(0.25), 0.0)
    assert command_vector(iter([{"pod": 0.3}, {"pod": 0.2}]), ("pod",)) == (0.5,)  # any iterable, taken once
