"""Abstract interface for splitting the workspace between robots."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import shapely
import torch
from torch import Tensor

#: What generates the cell of a robot in transit: where it is now, or its leg's end.
Generator = Literal["position", "target"]


def validate_bounds(bounds: Tensor) -> Tensor:
    """Check a workspace rectangle and return it as float64.

    Args:
        bounds: `2 x 2` tensor `[[x_lo, y_lo], [x_hi, y_hi]]` (BoTorch convention).

    Returns:
        The same rectangle as a float64 tensor of shape `2 x 2`.

    Raises:
        ValueError: If the shape is wrong, a value is not finite, or a side has
            no positive length.
    """
    bounds = torch.as_tensor(bounds, dtype=torch.float64)
    if bounds.shape != (2, 2):
        raise ValueError(f"bounds must have shape 2 x 2, got {tuple(bounds.shape)}")
    if not torch.isfinite(bounds).all():
        raise ValueError(f"bounds must be finite, got {bounds.tolist()}")
    if not (bounds[0] < bounds[1]).all():
        raise ValueError(f"bounds must satisfy lower < upper in x and y, got {bounds.tolist()}")
    return bounds


@dataclass(frozen=True)
class Generators:
    """Which point stands for each robot when the cells are made: options every partition
    takes (the registry sets them as :attr:`Partition.generators`).

    Args:
        generator: A robot in transit is its ``position`` (where it is now,
            mid-leg) or its ``target`` (the end of its leg). A partition whose
            cells do not follow the robots (FVP) is not affected.
    """

    generator: Generator = "position"

    def points(self, positions: Tensor, targets: Sequence[Tensor | None]) -> Tensor:
        """The `r x 2` points the partition is asked about.

        Args:
            positions: `r x 2` robot positions now.
            targets: Per robot, the `2` end of the leg under way, or None.

        Returns:
            ``positions``, or with ``target`` each robot in transit at its target
            (but where another robot already stands for that point: a cell needs
            distinct points).
        """
        if self.generator == "position":
            return positions
        points = positions.clone()
        for i, target in enumerate(targets):
            if target is None:
                continue
            taken = (points == target).all(dim=-1)
            taken[i] = False
            if not bool(taken.any()):
                points[i] = target
        return points


class Partition(ABC):
    """Assigns the workspace to robots; a robot only chooses targets in its own cell.

    Attributes:
        bounds: `2 x 2` float64 workspace rectangle `[[x_lo, y_lo], [x_hi, y_hi]]`.
        generators: Which point stands for a robot in transit (set by the registry).
    """

    generators: Generators = Generators()

    def __init__(self, bounds: Tensor) -> None:
        """Store the workspace.

        Args:
            bounds: `2 x 2` workspace rectangle `[[x_lo, y_lo], [x_hi, y_hi]]`.
        """
        self.bounds = validate_bounds(bounds)

    @abstractmethod
    def sites(self, positions: Tensor) -> Tensor:
        """`r x 2` generator sites of the cells for robot positions `r x 2`."""

    @abstractmethod
    def labels(self, positions: Tensor, points: Tensor) -> Tensor:
        """Index of the cell (robot) of each point (nearest site, ties -> lowest index).

        Args:
            positions: `r x 2` current robot positions.
            points: `n x 2` query points, e.g. the sampling candidates.

        Returns:
            LongTensor of shape `n` with values in `0..r-1`.
        """

    @abstractmethod
    def cells(self, positions: Tensor) -> list[shapely.Polygon]:
        """One cell polygon per robot, clipped to the workspace.

        Args:
            positions: `r x 2` current robot positions.

        Returns:
            `r` polygons; entry `i` is robot `i`'s cell.
        """

    def contains(self, positions: Tensor, robot: int, points: Tensor) -> Tensor:
        """Whether each point lies in robot's cell (`labels == robot`, same tie rule).

        Args:
            positions: `r x 2` current robot positions.
            robot: Index of the robot whose cell is queried.
            points: `n x 2` query points.

        Returns:
            BoolTensor of shape `n`.

        Raises:
            IndexError: If `robot` is not in `0..r-1`.
        """
        num_robots = positions.shape[0]
        if not 0 <= robot < num_robots:
            raise IndexError(f"robot index {robot} out of range for {num_robots} robots")
        # Derived from labels so that every point is in exactly one robot's cell.
        return self.labels(positions, points) == robot
