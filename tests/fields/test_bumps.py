"""The Gaussian bumps of the IPP benchmark: each instance drawn from its seed, its bumps'
count and spreads in their ranges, its maximum over the 30 x 30 grid exactly 1."""

from __future__ import annotations

import math
import unittest

import pytest
import torch

from adaptsamp.fields import FIELDS, GaussianBumps
from adaptsamp.testing import FieldTestCase
from adaptsamp.testing.cases import WORKSPACE

SQUARE = torch.tensor([[0.0, 0.0], [1.0, 1.0]], dtype=torch.float64)
INSTANCES = range(30)


def _bumps(instance: int, bounds=SQUARE, **options) -> GaussianBumps:
    return FIELDS.build({"name": "bumps", "instance": instance, **options}, bounds=bounds)


def test_each_instance_has_8_to_12_bumps_with_spreads_in_range():
    counts = []
    for i in INSTANCES:
        field = _bumps(i)
        counts.append(field.num_bumps)
        assert field.centres.shape == field.spreads.shape == (field.num_bumps, 2)
        assert bool(((field.centres >= 0) & (field.centres <= 1)).all())
        assert bool(((field.spreads >= 5e-5) & (field.spreads <= 2e-4)).all())
    assert min(counts) >= 8 and max(counts) <= 12
    assert len(set(counts)) >= 3  # the count is drawn, not fixed
    spreads = torch.cat([_bumps(i).spreads.reshape(-1) for i in INSTANCES])
    assert float(spreads.mean()) == pytest.approx(1.25e-4, rel=0.1)  # uniform's mean


def test_the_maximum_over_the_30_by_30_grid_is_exactly_1():
    for i in INSTANCES:
        field = _bumps(i)
        grid = field.evaluation_grid()
        assert grid.shape == (900, 2)
        values = field.evaluate_true(grid)
        assert float(values.max()) == 1.0
        assert float(values.min()) >= 0.0


def test_the_grid_holds_the_corners_row_by_row():
    grid = _bumps(0).evaluation_grid()
    assert grid[0].tolist() == [0.0, 0.0] and grid[-1].tolist() == [1.0, 1.0]
    assert grid[1].tolist() == pytest.approx([1 / 29, 0.0]) and grid[30].tolist() == [0.0, 1 / 29]


def test_an_instance_is_the_same_field_every_time_and_others_differ():
    a, b, c = _bumps(7), _bumps(7), _bumps(8)
    assert torch.equal(a.centres, b.centres) and torch.equal(a.spreads, b.spreads)
    grid = a.evaluation_grid()
    assert torch.equal(a.evaluate_true(grid), b.evaluate_true(grid))
    assert not torch.equal(a.evaluate_true(grid), c.evaluate_true(grid))


def test_one_bump_is_the_gaussian_of_the_task_by_hand():
    field = _bumps(3, min_bumps=1, max_bumps=1, grid=2)
    (mx, my), (sx, sy) = field.centres[0].tolist(), field.spreads[0].tolist()

    def bump(x: float, y: float) -> float:
        quad = (x - mx) ** 2 / math.sqrt(sx) + (y - my) ** 2 / math.sqrt(sy)
        return math.exp(-quad / 2) / (2 * math.pi * math.sqrt(sx) * math.sqrt(sy))

    corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
    peak = max(bump(x, y) for x, y in corners)
    points = torch.tensor([[mx, my], [0.3, 0.6], *corners], dtype=torch.float64)
    expected = torch.tensor([bump(x, y) / peak for x, y in points.tolist()], dtype=torch.float64)
    torch.testing.assert_close(field.evaluate_true(points), expected, rtol=1e-12, atol=0.0)
    # The standard deviation per axis is s^(1/4): one of them off the centre, e^(-1/2).
    off = torch.tensor([[mx + sx**0.25, my]], dtype=torch.float64)
    ratio = field.evaluate_true(off) / field.evaluate_true(points[:1])
    assert float(ratio) == pytest.approx(math.exp(-0.5), rel=1e-9)


def test_the_bumps_stretch_to_the_workspace():
    bounds = torch.tensor([[0.0, 0.0], [9.0, 14.0]], dtype=torch.float64)
    square, stretched = _bumps(4), _bumps(4, bounds=bounds)
    unit = square.evaluation_grid()
    torch.testing.assert_close(
        stretched.evaluate_true(unit * torch.tensor([9.0, 14.0], dtype=torch.float64)),
        square.evaluate_true(unit),
    )


def test_measurements_are_noise_free_to_1e_10_by_default():
    field = _bumps(0)
    assert field.noise_variance == 1e-10
    X = torch.full((2000, 2), 0.5, dtype=torch.float64)
    noise = field(X, generator=torch.Generator().manual_seed(1)) - field.evaluate_true(X)
    assert float(noise.abs().max()) < 1e-4


@pytest.mark.parametrize(
    "options, words",
    [
        ({"min_bumps": 5, "max_bumps": 4}, "min_bumps (5) must be at most max_bumps (4)"),
        ({"min_spread": 1e-3, "max_spread": 1e-4}, "min_spread (0.001) must be at most"),
    ],
)
def test_ranges_the_wrong_way_round_are_refused(options, words):
    with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)")):
        _bumps(0, **options)


class TestBumpsConformance(FieldTestCase, unittest.TestCase):
    def create_field(self):
        return GaussianBumps(WORKSPACE.bounds, instance=2)
