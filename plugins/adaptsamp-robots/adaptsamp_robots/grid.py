"""Ground robots on a lattice: 4-connected moves (Manhattan legs) at constant speed.

A robot that can only drive along the rows and columns of a lattice (aisles,
crop rows, a gridded floor) goes from ``a`` to ``b`` by axis-aligned steps,
so a leg is ``|dx| + |dy|`` long whatever the route. The route says where the
robot is along the way (what a dynamic partition and the team's positions in
the run files see):

- ``staircase``: steps of at most one lattice ``cell``, each along the axis
  that lags behind the straight line (of the two, the one whose share of the
  leg done, counted at the step's middle, is smaller; x on a tie), so the
  route stays within a cell of the straight line. Consecutive steps along one
  axis make one straight run.
- ``x_first`` / ``y_first``: one run along that axis, a turn, one run along the other.

Each turn (a change of axis) may cost ``turn_s`` seconds of standing still.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import torch
from torch import Tensor

from adaptsamp.options import Distance, NonNegativeDuration, Speed
from adaptsamp.robots import Leg, MotionModel

Route = Literal["staircase", "x_first", "y_first"]
#: Most lattice steps a staircase leg may take.
MAX_STEPS = 100_000


@dataclass(frozen=True)
class GridLeg(Leg):
    """A leg along lattice lines.

    Args:
        corners: `k x 2` Tensor: the start, each turn, and the end.
    """

    corners: Tensor


def _runs(dx: float, dy: float, cell: float, route: Route) -> list[tuple[int, float]]:
    """The leg's straight runs as (axis, signed length), in order."""
    if route != "staircase":
        order = [(0, dx), (1, dy)] if route == "x_first" else [(1, dy), (0, dx)]
        return [(axis, d) for axis, d in order if d != 0]
    nx, ny = math.ceil(abs(dx) / cell - 1e-9), math.ceil(abs(dy) / cell - 1e-9)
    if nx + ny > MAX_STEPS:  # a run must end: refuse, rather than crawl through millions
        raise ValueError(
            f"a leg of {abs(dx) + abs(dy):g} m is more than {MAX_STEPS:,} steps of {cell:g} m: "
            "use a larger cell"
        )
    runs: list[tuple[int, float]] = []
    i = j = 0
    while i < nx or j < ny:
        # The axis whose progress, at the middle of its next step, lags behind.
        take_x = j >= ny or (i < nx and (i + 0.5) / nx <= (j + 0.5) / ny)
        axis, step = (0, dx / nx) if take_x else (1, dy / ny)
        i, j = (i + 1, j) if take_x else (i, j + 1)
        if runs and runs[-1][0] == axis:
            runs[-1] = (axis, runs[-1][1] + step)
        else:
            runs.append((axis, step))
    return runs


class GridMotion(MotionModel):
    """4-connected motion on a lattice at constant speed: Manhattan legs.

    A leg from ``a`` to ``b`` is ``|dx| + |dy|`` metres long and takes that
    over ``speed``, plus ``turn_s`` per change of axis along its route.

    Args:
        speed: Driving speed in metres per second, in (0, 100].
        cell: The lattice's spacing in metres, in (0, 1e7] (the ``staircase``
            route's longest step; match it to the workspace's candidate spacing).
        route: ``staircase`` (close to the straight line), ``x_first`` or ``y_first``.
        turn_s: Seconds each turn costs (standing still at the corner), in [0, 1e6].
    """

    def __init__(
        self,
        speed: Speed,
        cell: Distance = 1.0,
        route: Route = "staircase",
        turn_s: NonNegativeDuration = 0.0,
    ) -> None:
        if not speed > 0 or not cell > 0 or not turn_s >= 0:
            raise ValueError("speed and cell must be > 0 and turn_s >= 0")
        self.speed, self.cell, self.route, self.turn_s = float(speed), float(cell), route, turn_s

    def leg(self, start: Tensor, end: Tensor) -> GridLeg:
        """The route's corners, its Manhattan length and duration."""
        start, end = start.to(torch.float64), end.to(torch.float64)
        dx, dy = (end - start).tolist()
        corners = [start]
        for axis, length in _runs(dx, dy, self.cell, self.route)[:-1]:
            step = torch.zeros(2, dtype=torch.float64)
            step[axis] = length
            corners.append(corners[-1] + step)
        corners.append(end)  # exactly the end, whatever the rounding of the steps
        length = abs(dx) + abs(dy)
        turns = len(corners) - 2
        duration = length / self.speed + turns * self.turn_s
        return GridLeg(start, end, length, duration, torch.stack(corners))

    def position(self, leg: Leg, elapsed: float) -> Tensor:
        """Along the route's runs at ``speed``, standing ``turn_s`` at each turn."""
        if not isinstance(leg, GridLeg) or leg.duration <= 0 or elapsed >= leg.duration:
            return leg.end
        clock = max(elapsed, 0.0)
        corners = leg.corners
        for k in range(len(corners) - 1):
            run = float((corners[k + 1] - corners[k]).abs().sum()) / self.speed
            if clock <= run:
                return corners[k] + (corners[k + 1] - corners[k]) * (clock / run)
            clock -= run
            if k < len(corners) - 2:  # a turn at corner k + 1
                if clock <= self.turn_s:
                    return corners[k + 1]
                clock -= self.turn_s
        return leg.end
