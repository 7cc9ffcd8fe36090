"""The weighted Voronoi partition: a power diagram whose cells' areas follow the robots'
weights, equal to the ordinary Voronoi cells for equal robots."""

import math
import unittest
from dataclasses import replace

import pytest
import shapely
import torch
from adaptsamp_robots import WeightedVoronoi, balanced_weights, robot_weights, weighted_voronoi

from adaptsamp.cli import main
from adaptsamp.partition import PARTITIONS, nearest_site
from adaptsamp.registry import Component
from adaptsamp.robots import MOTION_MODELS, UGVS, Leg, MotionModel
from adaptsamp.testing import PartitionTestCase

D = torch.float64
BOUNDS = torch.tensor([[0.0, 0.0], [9.0, 14.0]], dtype=D)
AREA = 126.0
STARTS = torch.tensor([r.start for r in UGVS], dtype=D)
SPEEDS = [0.5, 0.8, 1.2, 0.7]


def team(speeds=(0.5, 0.8, 1.2), starts=None, **cost):
    starts = STARTS if starts is None else starts
    robots = []
    for i, (speed, start) in enumerate(zip(speeds, starts.tolist(), strict=True)):
        motion = Component("straight_line", {"speed": speed})
        options = {k: v[i] for k, v in cost.items()}
        robots.append(
            replace(
                UGVS[0], start=tuple(start), motion=motion, cost=Component("time_budget", options)
            )
        )
    return robots


def unequal(team_):
    """The conformance teams with unequal speeds."""
    return [
        replace(r, motion=Component("straight_line", {"speed": SPEEDS[i]}))
        for i, r in enumerate(team_)
    ]


class TestDynamicBySpeed(PartitionTestCase, unittest.TestCase):
    def create_partition(self, bounds, team_):
        return weighted_voronoi(bounds, unequal(team_))


class TestFixedWorkspaceShare(PartitionTestCase, unittest.TestCase):
    def create_partition(self, bounds, team_):
        return weighted_voronoi(bounds, unequal(team_), share="workspace", fixed=True)


class TestEqualRobots(PartitionTestCase, unittest.TestCase):
    def create_partition(self, bounds, team_):
        return weighted_voronoi(bounds, team_)


def areas(partition, positions):
    return torch.tensor([c.area for c in partition.cells(positions)], dtype=D)


def test_cell_areas_grow_with_speed_in_proportion_to_the_voronoi_share():
    speeds = torch.tensor([0.5, 0.8, 1.2], dtype=D)
    weighted = weighted_voronoi(BOUNDS, team(speeds.tolist()))
    plain = PARTITIONS.build("voronoi", bounds=BOUNDS, team=team(speeds.tolist()))
    mine, voronoi = areas(weighted, STARTS), areas(plain, STARTS)
    ratio = mine / voronoi / speeds
    assert torch.allclose(ratio, ratio[0].expand(3), rtol=1e-8), ratio
    assert float(mine.sum()) == pytest.approx(AREA, rel=1e-12)
    # The slowest robot lost area, the fastest gained.
    assert mine[0] < voronoi[0] and mine[2] > voronoi[2]


def test_workspace_share_gives_each_robot_its_weight_s_fraction_wherever_it_stands():
    speeds = [0.5, 0.8, 1.2]
    for starts in (STARTS, torch.tensor([[0.5, 0.5], [1.5, 0.5], [8.5, 13.5]], dtype=D)):
        partition = weighted_voronoi(BOUNDS, team(speeds, starts), share="workspace")
        expected = torch.tensor(speeds, dtype=D) / sum(speeds) * AREA
        assert torch.allclose(areas(partition, starts), expected, rtol=1e-8)


def test_weights_from_the_battery():
    robots = team((0.8, 0.8, 0.8), battery_s=[300.0, 500.0, 700.0])
    assert robot_weights(robots, "battery").tolist() == [300.0, 500.0, 700.0]
    partition = weighted_voronoi(BOUNDS, robots, by="battery", share="workspace")
    assert torch.allclose(areas(partition, STARTS), torch.tensor([25.2, 42.0, 58.8], dtype=D))


def test_equal_weights_give_the_ordinary_voronoi_cells_and_labels():
    grid = torch.stack(
        torch.meshgrid(torch.arange(10.0, dtype=D), torch.arange(15.0, dtype=D), indexing="xy"),
        dim=-1,
    ).reshape(-1, 2)
    for fixed in (False, True):
        robots = team((0.8, 0.8, 0.8))
        weighted = weighted_voronoi(BOUNDS, robots, fixed=fixed)
        plain = PARTITIONS.build({"name": "voronoi", "fixed": fixed}, bounds=BOUNDS, team=robots)
        for positions in (STARTS, torch.tensor([[1.0, 1.0], [8.0, 2.0], [4.5, 13.0]], dtype=D)):
            for a, b in zip(weighted.cells(positions), plain.cells(positions), strict=True):
                assert a.equals(b)
            assert torch.equal(weighted.labels(positions, grid), plain.labels(positions, grid))


def test_two_robots_facing_each_other_the_faster_owns_more():
    starts = torch.tensor([[4.5, 4.0], [4.5, 10.0]], dtype=D)
    partition = weighted_voronoi(BOUNDS, team((0.5, 1.5), starts))
    slow, fast = partition.cells(starts)
    assert fast.area == pytest.approx(3 * slow.area, rel=1e-8)  # Voronoi halves, times 1 : 3
    # A power diagram: the boundary is still a straight line across the workspace.
    shared = slow.intersection(fast)
    assert isinstance(shared, shapely.LineString) and shared.length == pytest.approx(9.0)


def test_dynamic_cells_follow_the_robots_and_fixed_ones_stay():
    moved = torch.tensor([[1.0, 1.0], [8.0, 2.0], [4.5, 13.0]], dtype=D)
    dynamic, fixed = (weighted_voronoi(BOUNDS, team(), fixed=f) for f in (False, True))
    assert not all(
        a.equals(b) for a, b in zip(dynamic.cells(STARTS), dynamic.cells(moved), strict=True)
    )
    assert all(a.equals(b) for a, b in zip(fixed.cells(STARTS), fixed.cells(moved), strict=True))
    power = dynamic.power_weights(moved)
    labels = nearest_site(moved, STARTS, power)
    assert torch.equal(dynamic.labels(moved, STARTS), labels)


def test_balanced_weights_converge_on_crowded_unequal_teams():
    generator = torch.Generator().manual_seed(0)
    for _ in range(20):
        r = int(torch.randint(2, 7, (1,), generator=generator))
        sites = torch.rand(r, 2, generator=generator, dtype=D) * torch.tensor([9.0, 14.0], dtype=D)
        weights = 0.2 + 3 * torch.rand(r, generator=generator, dtype=D)
        targets = weights / weights.sum() * AREA
        power = balanced_weights(sites, targets, BOUNDS)
        partition = WeightedVoronoi(BOUNDS, weights, sites, share="workspace")
        assert torch.allclose(partition.power_weights(sites), power)
        assert torch.allclose(areas(partition, sites), targets, atol=1e-7)


class Hover(MotionModel):
    """A motion model without a speed option."""

    def __init__(self, seconds: float = 1.0) -> None:
        self.seconds = seconds

    def leg(self, start, end):
        return Leg(start, end, float((end - start).norm()), self.seconds)

    def position(self, leg, elapsed):
        return leg.end


def test_weights_that_cannot_be_read_are_refused():
    MOTION_MODELS.add("test_hover", Hover)
    try:
        robots = [replace(r, motion=Component("test_hover")) for r in team()]
        with pytest.raises(ValueError, match="robot 0's motion model 'test_hover' has no speed"):
            weighted_voronoi(BOUNDS, robots)
    finally:
        MOTION_MODELS.remove("test_hover")
    mixed = team()
    mixed[1] = replace(mixed[1], cost=Component("energy", {"capacity_j": 4000.0, "power_w": 5.0}))
    with pytest.raises(ValueError, match=r"different units \(J, s\)"):
        weighted_voronoi(BOUNDS, mixed, by="battery")
    with pytest.raises(ValueError, match="positive"):
        WeightedVoronoi(BOUNDS, torch.tensor([1.0, 0.0, 1.0]), STARTS)


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        (
            "scenarios.DVP.partition={name: weighted_voronoi, by: battery}",
            "scenarios.DVP.partition: weighted_voronoi: the robots' budgets are in different units",
        ),
        (
            "scenarios.DVP.partition={name: weighted_voronoi, by: fuel}",
            "scenarios.DVP.partition.by: must be 'speed' or 'battery', got 'fuel'",
        ),
        (
            "scenarios.DVP.partition={name: weighted_voronoi, fixed: 1}",
            "scenarios.DVP.partition.fixed: must be true or false, got 1",
        ),
    ],
)
def test_bad_partition_settings_exit_2_naming_the_key(tmp_path, capsys, setting, message):
    config = tmp_path / "c.yaml"
    config.write_text(
        "sweep: {scenarios: [DVP], variants: [MaxVar], sources: [[4, 7]]}\n"
        "scenarios:\n  DVP:\n    team: {cost: [time_budget, {name: energy, capacity_j: 900,"
        " power_w: 2}, time_budget]}\n"
    )
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out), "--quiet", "--set", setting]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"adaptsamp: error: {message}"), err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_the_partition_is_registered_with_its_options():
    entry = PARTITIONS.entry("weighted_voronoi")
    assert entry.source == "adaptsamp-robots" and entry.plugin
    # every partition also takes the generator of a robot in transit (adaptsamp.partition)
    assert entry.defaults() == {
        "by": "speed",
        "share": "voronoi",
        "fixed": False,
        "generator": "position",
    }
    built = PARTITIONS.build(
        {"name": "weighted_voronoi", "share": "workspace"}, bounds=BOUNDS, team=team()
    )
    assert isinstance(built, WeightedVoronoi) and built.share == "workspace"
    assert math.isclose(sum(c.area for c in built.cells(STARTS)), AREA)
