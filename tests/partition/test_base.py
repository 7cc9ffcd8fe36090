"""What every partition takes: which point stands for a robot in transit (Generators)."""

import pytest
import torch
from pydantic import ValidationError

from adaptsamp.partition import PARTITIONS, Generators
from adaptsamp.robots import UGVS

D = torch.float64
BOUNDS = torch.tensor([[0.0, 0.0], [9.0, 14.0]], dtype=D)
POSITIONS = torch.tensor([[3.0, 2.0], [3.5, 6.0], [7.0, 7.0]], dtype=D)


def test_position_is_where_the_robots_are():
    targets = [None, torch.tensor([3.0, 10.0], dtype=D), None]
    assert torch.equal(Generators().points(POSITIONS, targets), POSITIONS)


def test_target_stands_for_a_robot_in_transit():
    targets = [None, torch.tensor([3.0, 10.0], dtype=D), torch.tensor([8.0, 9.0], dtype=D)]
    points = Generators("target").points(POSITIONS, targets)
    assert points.tolist() == [[3.0, 2.0], [3.0, 10.0], [8.0, 9.0]]
    assert POSITIONS[1].tolist() == [3.5, 6.0]  # the positions are not changed


def test_a_target_where_another_robot_stands_keeps_the_position():
    # Robot 1 heads to where robot 0 stands (its cell's last free point, say).
    targets = [None, POSITIONS[0].clone(), None]
    assert torch.equal(Generators("target").points(POSITIONS, targets), POSITIONS)


def test_every_partition_takes_the_generator_from_its_options():
    built = PARTITIONS.build({"name": "voronoi", "generator": "target"}, bounds=BOUNDS, team=UGVS)
    assert built.generators == Generators("target")
    assert PARTITIONS.build("voronoi", bounds=BOUNDS, team=UGVS).generators == Generators()
    assert PARTITIONS.entry("voronoi").defaults() == {"fixed": False, "generator": "position"}
    with pytest.raises(ValidationError) as err:
        PARTITIONS.component({"name": "voronoi", "generator": "goal"})
    assert err.value.errors()[0]["loc"] == ("generator",)
