"""The lattice robot: Manhattan legs, routes along the lattice, turns, position along a leg."""

import math
import unittest

import pytest
import torch
from adaptsamp_robots import GridLeg, GridMotion

from adaptsamp.robots import MOTION_MODELS
from adaptsamp.testing import MotionModelTestCase

D = torch.float64


def point(x, y):
    return torch.tensor([x, y], dtype=D)


class TestStaircase(MotionModelTestCase, unittest.TestCase):
    def create_motion_model(self):
        return GridMotion(speed=0.8)


class TestXFirstWithTurns(MotionModelTestCase, unittest.TestCase):
    def create_motion_model(self):
        return GridMotion(speed=0.8, route="x_first", turn_s=1.5)


class TestYFirst(MotionModelTestCase, unittest.TestCase):
    def create_motion_model(self):
        return GridMotion(speed=1.2, cell=0.5, route="y_first")


def test_a_leg_is_manhattan_whatever_the_route():
    for route in ("staircase", "x_first", "y_first"):
        leg = GridMotion(speed=0.5, route=route).leg(point(1, 2), point(4, 6))
        assert leg.length == 7.0 and leg.duration == 14.0
        steps = leg.corners.diff(dim=0)
        assert bool(((steps == 0).sum(dim=1) >= 1).all()), "every run is along one axis"
        assert float(steps.abs().sum()) == pytest.approx(7.0)


def test_staircase_corners_lie_on_the_lattice_within_a_cell_of_the_straight_line():
    leg = GridMotion(speed=1.0).leg(point(0, 0), point(3, 7))
    corners = leg.corners
    assert torch.equal(corners, corners.round()), corners
    # Distance of each corner from the line y = 7x / 3.
    off = (7 * corners[:, 0] - 3 * corners[:, 1]).abs() / math.hypot(7, 3)
    assert float(off.max()) <= 1.0
    assert torch.equal(corners[0], point(0, 0)) and torch.equal(corners[-1], point(3, 7))


def test_l_shaped_routes_turn_once_at_their_corner():
    x_first = GridMotion(speed=1.0, route="x_first").leg(point(1, 2), point(4, 6))
    y_first = GridMotion(speed=1.0, route="y_first").leg(point(1, 2), point(4, 6))
    assert x_first.corners.tolist() == [[1, 2], [4, 2], [4, 6]]
    assert y_first.corners.tolist() == [[1, 2], [1, 6], [4, 6]]
    straight = GridMotion(speed=1.0, route="x_first").leg(point(1, 2), point(1, 6))
    assert straight.corners.tolist() == [[1, 2], [1, 6]]


def test_turns_cost_time_and_the_robot_stands_at_the_corner():
    motion = GridMotion(speed=2.0, route="x_first", turn_s=3.0)
    leg = motion.leg(point(0, 0), point(4, 2))
    assert leg.duration == pytest.approx(3.0 + 3.0)  # 6 m at 2 m/s, one turn
    assert torch.allclose(motion.position(leg, 1.0), point(2, 0))
    for t in (2.0, 3.5, 5.0):  # at the corner from 2 s to 5 s
        assert torch.allclose(motion.position(leg, t), point(4, 0))
    assert torch.allclose(motion.position(leg, 5.5), point(4, 1))
    staircase = GridMotion(speed=1.0, turn_s=1.0).leg(point(0, 0), point(2, 2))
    assert staircase.corners.shape[0] - 2 == 3 and staircase.duration == pytest.approx(4 + 3)


def test_position_moves_at_speed_along_the_route():
    motion = GridMotion(speed=1.0)
    leg = motion.leg(point(0, 0), point(3, 7))
    previous = leg.start
    for k in range(1, 101):
        now = motion.position(leg, leg.duration * k / 100)
        travelled = float((now - previous).abs().sum())
        assert travelled == pytest.approx(leg.duration / 100, abs=1e-9)
        previous = now
    assert torch.equal(motion.position(leg, leg.duration), point(3, 7))


def test_off_lattice_ends_stay_within_a_cell_of_the_straight_line():
    start, end = point(0.25, 0), point(2.75, 1.5)
    leg = GridMotion(speed=1.0, cell=1.0).leg(start, end)
    assert isinstance(leg, GridLeg) and leg.length == pytest.approx(4.0)
    direction = (end - start) / (end - start).norm()
    normal = torch.stack([-direction[1], direction[0]])
    assert float(((leg.corners - start) @ normal).abs().max()) <= 1.0
    assert leg.corners.shape[0] > 3, "a staircase, not an L"


def test_registered_with_its_options():
    motion = MOTION_MODELS.build({"name": "grid", "speed": 0.8, "route": "y_first"})
    assert isinstance(motion, GridMotion) and motion.route == "y_first"
    assert MOTION_MODELS.entry("grid").source == "adaptsamp-robots"


def test_a_cell_too_small_for_a_leg_is_refused_not_crawled():
    motion = GridMotion(speed=1.0, cell=1e-5)
    assert motion.leg(point(0, 0), point(0.5, 0.5)).length == 1.0  # 100,000 steps: fine
    with pytest.raises(ValueError, match="more than 100,000 steps of 1e-05 m"):
        motion.leg(point(0, 0), point(9, 14))
