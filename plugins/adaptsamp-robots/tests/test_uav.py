"""The UAV: trapezoidal speed profile (durations, position along a leg) and hover energy."""

import math
import unittest

import pytest
import torch
from adaptsamp_robots import HoverEnergy, TrapezoidalFlight

from adaptsamp.robots import COST_MODELS, MOTION_MODELS, Leg, StraightLine
from adaptsamp.testing import CostModelTestCase, MotionModelTestCase

D = torch.float64


def point(x, y):
    return torch.tensor([x, y], dtype=D)


class TestTrapezoidal(MotionModelTestCase, unittest.TestCase):
    def create_motion_model(self):
        return TrapezoidalFlight(speed=3.6, acceleration=1.5)


class TestTrapezoidalBrakingHarder(MotionModelTestCase, unittest.TestCase):
    def create_motion_model(self):
        return TrapezoidalFlight(speed=2.0, acceleration=1.0, deceleration=4.0)


class TestHoverEnergy(CostModelTestCase, unittest.TestCase):
    def create_cost_model(self):
        return HoverEnergy(capacity_j=2000.0, j_per_m=5.0, j_per_sample=1.0)


def test_a_long_leg_cruises_and_a_short_one_never_reaches_cruise_speed():
    uav = TrapezoidalFlight(speed=4.0, acceleration=2.0, deceleration=1.0)
    # Ramps: 4^2/(2*2) + 4^2/(2*1) = 4 + 8 = 12 m in 2 + 4 = 6 s.
    long = uav.leg(point(0, 0), point(20, 0))
    assert long.duration == pytest.approx(6.0 + 8.0 / 4.0)
    # 6 m: v_p = sqrt(2 * 6 * 2 * 1 / 3) = sqrt(8); T = v_p / 2 + v_p / 1.
    short = uav.leg(point(0, 0), point(6, 0))
    assert short.duration == pytest.approx(math.sqrt(8) * 1.5)
    peak, up, cruise, down = uav.profile(6.0)
    assert peak < 4.0 and cruise == 0.0 and up == pytest.approx(peak / 2)


def test_acceleration_costs_time_against_constant_speed_most_on_short_hops():
    uav, straight = TrapezoidalFlight(speed=3.6, acceleration=1.5), StraightLine(3.6)
    ratios = []
    for length in (1.0, 3.0, 10.0, 100.0):
        a, b = point(0, 0), point(length, 0)
        ratios.append(uav.leg(a, b).duration / straight.leg(a, b).duration)
    assert all(r > 1 for r in ratios)
    assert ratios == sorted(ratios, reverse=True)
    # Far away, the extra time tends to v / a (half of each ramp's time is lost).
    far = uav.leg(point(0, 0), point(1000, 0)).duration - 1000 / 3.6
    assert far == pytest.approx(3.6 / 1.5)


def test_position_follows_the_profile():
    uav = TrapezoidalFlight(speed=4.0, acceleration=2.0)
    leg = uav.leg(point(0, 0), point(0, 20))  # ramps of 4 m and 2 s each, 12 m cruising 3 s
    assert leg.duration == pytest.approx(7.0)
    expected = {0.0: 0.0, 1.0: 1.0, 2.0: 4.0, 3.5: 10.0, 5.0: 16.0, 6.0: 19.0, 7.0: 20.0}
    for t, y in expected.items():
        assert torch.allclose(uav.position(leg, t), point(0, y)), (t, uav.position(leg, t))
    distances = [uav.distance(20.0, 7.0 * k / 200) for k in range(201)]
    assert all(b >= a for a, b in zip(distances, distances[1:], strict=False))


def test_hover_power_from_momentum_theory():
    cost = HoverEnergy(mass_kg=1.5, rotor_area_m2=0.18, figure_of_merit=0.6, air_density=1.225)
    ideal = (1.5 * 9.80665) ** 1.5 / math.sqrt(2 * 1.225 * 0.18)
    assert cost.hover_w == pytest.approx(ideal / 0.6)
    assert 140 < cost.hover_w < 143  # ~142 W for a 1.5 kg quadrotor
    # Twice the mass: 2^1.5 the power.
    heavy = HoverEnergy(mass_kg=3.0, rotor_area_m2=0.18, figure_of_merit=0.6)
    assert heavy.hover_w / cost.hover_w == pytest.approx(2**1.5)
    assert HoverEnergy(hover_w=180.0).hover_w == 180.0


def test_a_leg_costs_hover_power_for_all_the_time_aloft_plus_distance_and_sample():
    cost = HoverEnergy(capacity_j=5000.0, hover_w=150.0, j_per_m=4.0, j_per_sample=2.0)
    leg = Leg(point(0, 0), point(3, 4), 5.0, 2.5)
    assert cost.cost(leg, sample_time_s=2.0) == pytest.approx(150 * 4.5 + 4 * 5 + 2)
    assert cost.budget == 5000.0 and cost.unit == "J"


def test_the_default_battery_lasts_about_the_study_s_500_s_of_hover():
    cost = HoverEnergy()
    assert 480 < cost.budget / cost.hover_w < 510


def test_registered_with_their_options():
    flight = MOTION_MODELS.build({"name": "trapezoidal", "speed": 3.0, "acceleration": 1.0})
    assert isinstance(flight, TrapezoidalFlight) and flight.deceleration == 1.0
    cost = COST_MODELS.build({"name": "hover_energy", "mass_kg": 2.0})
    assert isinstance(cost, HoverEnergy)
    with pytest.raises(ValueError, match="figure_of_merit"):
        COST_MODELS.component({"name": "hover_energy", "figure_of_merit": 1.5})
