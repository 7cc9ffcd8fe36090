"""Scenarios: a team, its partition, and the opening each robot starts with (SPEC 6)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from torch import Tensor

from adaptsamp.robots import UAV, UGVS, RobotSpec
from adaptsamp.scenarios.openings import Opening, RandomWalk, Sweep

#: Builds a robot's opening: (robot index, its start `d` Tensor, baseline?) -> Opening.
OpeningFactory = Callable[[int, Tensor, bool], Opening]


@dataclass(frozen=True)
class Scenario:
    """How a run is set up, apart from its variant.

    Args:
        name: The study's name for it (HT, RW, FVP, DVP).
        robots: The team.
        opening: Builds each robot's opening; the flag says the variant is the
            baseline, for openings that then run on (the random walk).
        partition: Name of the partition of the workspace among robots
            (``adaptsamp.partition.PARTITIONS``), or None for the whole workspace.
    """

    name: str
    robots: tuple[RobotSpec, ...]
    opening: OpeningFactory
    partition: str | None = None


def _at_least(name: str, value: float, low: float) -> None:
    if not value >= low:
        raise ValueError(f"{name} must be >= {low}, got {value}")


def sweep_first(
    bounds: Tensor, robots: list[RobotSpec] | None = None, rows: int = 6, cols: int = 6
) -> Scenario:
    """HT: a boustrophedon sweep, then adaptive; the baseline is the sweep alone."""
    # A sweep needs both ends of a row and both end rows: at least 2 x 2 points.
    _at_least("rows", rows, 2)
    _at_least("cols", cols, 2)

    def opening(index: int, start: Tensor, baseline: bool) -> Opening:
        return Sweep(bounds, start, rows, cols)

    return Scenario("HT", tuple(robots or [UAV]), opening)


def _walk_first(
    name: str,
    robots: list[RobotSpec],
    walk_samples: int,
    step: float,
    partition: str | None,
) -> Scenario:
    # The map needs one sample before an information function can be asked.
    _at_least("walk_samples", walk_samples, 1)
    if not step > 0:
        raise ValueError(f"step must be > 0, got {step}")

    def opening(index: int, start: Tensor, baseline: bool) -> Opening:
        return RandomWalk(None if baseline else walk_samples, step)

    return Scenario(name, tuple(robots), opening, partition)


def random_walk_first(
    bounds: Tensor,
    robots: list[RobotSpec] | None = None,
    walk_samples: int = 15,
    step: float = 3.0,
) -> Scenario:
    """RW: a random walk of ``walk_samples`` samples, then adaptive; the baseline walks on."""
    return _walk_first("RW", robots or [UAV], walk_samples, step, None)


def fixed_voronoi(
    bounds: Tensor,
    robots: list[RobotSpec] | None = None,
    walk_samples: int = 5,
    step: float = 3.0,
) -> Scenario:
    """FVP: each robot walks, then samples adaptively, in its initial Voronoi cell."""
    return _walk_first("FVP", robots or list(UGVS), walk_samples, step, "fixed")


def dynamic_voronoi(
    bounds: Tensor,
    robots: list[RobotSpec] | None = None,
    walk_samples: int = 5,
    step: float = 3.0,
) -> Scenario:
    """DVP: as FVP, with the cells recomputed from current positions at every request."""
    return _walk_first("DVP", robots or list(UGVS), walk_samples, step, "dynamic")
