"""Openings: the non-adaptive behaviour a scenario starts with (sweep, random walk)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated

import torch
from pydantic import Field, Strict
from torch import Tensor

from adaptsamp.options import Count, Distance
from adaptsamp.registry import Registry

#: Maps `n x d` points to an `n` bool mask: whether each lies in the robot's region.
RegionTest = Callable[[Tensor], Tensor]


@dataclass
class Request:
    """What a robot knows when it asks for its next waypoint.

    Args:
        position: `d` Tensor, the robot's position.
        in_region: Membership test of its region (its cell, or the workspace).
        region_candidates: `c` bool Tensor, the candidates inside its region.
        candidates: `c x d` Tensor of all candidates.
        generator: The robot's own random stream.
    """

    position: Tensor
    in_region: RegionTest
    region_candidates: Tensor
    candidates: Tensor
    generator: torch.Generator


class Opening(ABC):
    """Yields waypoints until it is over (then the information function takes over).

    Openings are registered in :data:`OPENINGS` by factories called with the
    workspace ``bounds`` (`2 x 2`), the robot's ``start`` (`2`) and ``baseline``
    (whether the run's variant is the scenario's non-adaptive baseline, for
    openings that then go on until the budget is spent), then their options.
    """

    @abstractmethod
    def next_target(self, request: Request) -> Tensor | None:
        """The next `d` waypoint, or None when the opening is finished."""


class Sweep(Opening):
    """Boustrophedon sweep in horizontal strips over the workspace (HT, docs/method.md §6).

    Args:
        bounds: `2 x 2` workspace bounds.
        start: `2` Tensor, the robot's start; the sweep begins at the row end
            nearest to it (ties: the first row's left end first).
        rows: Rows evenly spaced over ``y``.
        cols: Points evenly spaced over ``x`` per row.
    """

    def __init__(self, bounds: Tensor, start: Tensor, rows: int = 6, cols: int = 6) -> None:
        self.waypoints = sweep_waypoints(bounds, start, rows, cols)
        self._next = 0

    def next_target(self, request: Request) -> Tensor | None:
        """The next sweep point, or None after the last."""
        if self._next >= len(self.waypoints):
            return None
        self._next += 1
        return self.waypoints[self._next - 1]


def sweep_waypoints(bounds: Tensor, start: Tensor, rows: int, cols: int) -> Tensor:
    """`(rows * cols) x 2` boustrophedon waypoints, from the row end nearest ``start``."""
    ys = torch.linspace(float(bounds[0, 1]), float(bounds[1, 1]), rows, dtype=torch.float64)
    xs = torch.linspace(float(bounds[0, 0]), float(bounds[1, 0]), cols, dtype=torch.float64)
    ends = torch.tensor(
        [[xs[0], ys[0]], [xs[-1], ys[0]], [xs[0], ys[-1]], [xs[-1], ys[-1]]],
        dtype=torch.float64,
    )
    first = int(torch.argmin((ends - start).norm(dim=-1)))
    row_order = ys if first < 2 else ys.flip(0)
    left_first = first % 2 == 0
    points = []
    for r, y in enumerate(row_order):
        row_xs = xs if (r % 2 == 0) == left_first else xs.flip(0)
        points.append(torch.stack([row_xs, y.expand(cols)], dim=-1))
    return torch.cat(points)


#: Up, down, left, right.
MOVES = torch.tensor([[0.0, 1.0], [0.0, -1.0], [-1.0, 0.0], [1.0, 0.0]], dtype=torch.float64)


class RandomWalk(Opening):
    """Steps of fixed length up, down, left or right, uniformly among those that stay
    in the robot's region (RW, and the multi-robot start, docs/method.md §6).

    If no move stays inside (a small cell), the robot goes to the nearest
    candidate of its region instead (ties: lowest index); a region that holds
    no candidate offers the candidate nearest to the robot.

    Args:
        steps: Number of walk samples; None walks until the battery is spent
            (the baseline).
        step: Step length in metres.
    """

    def __init__(self, steps: int | None, step: float = 3.0) -> None:
        self.steps = steps
        self.step = float(step)
        self.taken = 0

    def next_target(self, request: Request) -> Tensor | None:
        """A random step from the current position, or None once ``steps`` are taken."""
        if self.steps is not None and self.taken >= self.steps:
            return None
        self.taken += 1
        options = request.position + self.step * MOVES
        inside = request.in_region(options).nonzero().squeeze(-1)
        if inside.numel() == 0:
            return _nearest_candidate(request)
        pick = int(torch.randint(inside.numel(), (1,), generator=request.generator))
        return options[inside[pick]]


class MeasureAtStart(Opening):
    """One measurement where the robot stands, then the planner (a path-planning task's
    start: the map begins from that one measurement)."""

    def __init__(self) -> None:
        self.taken = False

    def next_target(self, request: Request) -> Tensor | None:
        """The robot's own position once, then None."""
        if self.taken:
            return None
        self.taken = True
        return request.position


def _nearest_candidate(request: Request) -> Tensor:
    index = request.region_candidates.nonzero().squeeze(-1)
    dist = (request.candidates[index] - request.position).norm(dim=-1)
    return request.candidates[index[int(torch.argmin(dist))]]


#: The most points a sweep may have (checked before they are made): far more than a
#: battery visits, far fewer than would fill memory.
MAX_SWEEP_POINTS = 10_000
#: Rows or points per row of a sweep: it needs both ends of a row and both end rows.
SweepCount = Annotated[int, Strict(), Field(ge=2, le=MAX_SWEEP_POINTS // 2)]


def sweep(
    bounds: Tensor, start: Tensor, baseline: bool, rows: SweepCount = 6, cols: SweepCount = 6
) -> Sweep:
    """A boustrophedon sweep of ``rows`` x ``cols`` points; the baseline is the sweep alone.

    Args:
        bounds: `2 x 2` workspace bounds.
        start: `2` Tensor, the robot's start.
        baseline: Whether the run is the scenario's baseline (the sweep alone).
        rows: Rows of the sweep, at least 2 (rows x cols at most 10,000).
        cols: Points per row, at least 2.
    """
    if rows * cols > MAX_SWEEP_POINTS:
        raise ValueError(
            f"rows x cols must be at most {MAX_SWEEP_POINTS:,}: a sweep of more than "
            f"{MAX_SWEEP_POINTS:,} points is not an opening"
        )
    return Sweep(bounds, start, rows, cols)


def random_walk(
    bounds: Tensor, start: Tensor, baseline: bool, samples: Count = 15, step: Distance = 3.0
) -> RandomWalk:
    """A random walk of ``samples`` steps of ``step`` m; the baseline walks on until the
    budget is spent.

    Args:
        bounds: `2 x 2` workspace bounds.
        start: `2` Tensor, the robot's start.
        baseline: Whether the run is the scenario's baseline (it walks on).
        samples: Walk samples, in [1, 100000].
        step: Step length in metres, in (0, 1e7].
    """
    return RandomWalk(None if baseline else samples, step)


def measure_at_start(bounds: Tensor, start: Tensor, baseline: bool) -> MeasureAtStart:
    """One measurement where the robot stands, then the planner.

    Args:
        bounds: `2 x 2` workspace bounds.
        start: `2` Tensor, the robot's start.
        baseline: Whether the run is the scenario's baseline (it then measures once).
    """
    return MeasureAtStart()


OPENINGS: Registry[Opening] = Registry(
    "opening", context=("bounds", "start", "baseline"), base=Opening
)
OPENINGS.add("sweep", sweep)
OPENINGS.add("random_walk", random_walk)
OPENINGS.add("start", measure_at_start)
