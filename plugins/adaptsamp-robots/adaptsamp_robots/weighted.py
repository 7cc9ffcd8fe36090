"""Weighted Voronoi cells for a team of unequal robots: a power diagram whose areas follow
each robot's weight (its speed, or its battery).

Robot ``i``'s cell is ``{q : |q - p_i|^2 - w_i <= |q - p_j|^2 - w_j for all j}``
(a power diagram: convex cells, straight edges, equal ``w`` give the
ordinary Voronoi cells). The power weights ``w`` are not the robots' weights
``c`` themselves but chosen so that the cells get the areas the robots'
weights ask for:

- ``share: voronoi``: each cell is its ordinary Voronoi cell, grown or shrunk
  in proportion to the robot's weight, ``area_i ~ c_i * V_i`` (``V_i`` the
  Voronoi cell's area), scaled to fill the workspace. Equal weights give the
  Voronoi cells; a robot twice as fast as its neighbour gets twice the share
  it would have had.
- ``share: workspace``: ``area_i ~ c_i`` wherever the robots stand.

Such weights exist and are unique up to a common constant (the area of
cell ``i`` grows with ``w_i`` and shrinks with the others). They are found
by Newton's method on the cells' areas: ``d area_i / d w_j = -l_ij / (2 d_ij)``
for neighbours sharing an edge of length ``l_ij`` whose sites are ``d_ij``
apart, the step halved until the largest area error falls.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
import shapely
import torch
from torch import Tensor

from adaptsamp.options import Switch
from adaptsamp.partition import (
    Partition,
    nearest_site,
    power_cells,
    validate_sites,
    voronoi_cells,
)
from adaptsamp.robots import COST_MODELS, MOTION_MODELS, RobotSpec

Share = Literal["voronoi", "workspace"]
WeightBy = Literal["speed", "battery"]
#: Largest area error accepted, as a fraction of the workspace.
AREA_TOLERANCE = 1e-9
MAX_STEPS = 60


def _edges(cells: list[shapely.Polygon], sites: np.ndarray, tolerance: float) -> np.ndarray:
    """`r x r` matrix of ``l_ij / (2 d_ij)`` for the cells' shared edges (0 elsewhere)."""
    r = len(cells)
    out = np.zeros((r, r))
    for i in range(r):
        for j in range(i):
            if cells[i].is_empty or cells[j].is_empty:
                continue
            shared = cells[i].boundary.intersection(cells[j].buffer(tolerance)).length
            out[i, j] = out[j, i] = shared / (2 * np.hypot(*(sites[i] - sites[j])))
    return out


def balanced_weights(
    sites: Tensor,
    targets: Tensor,
    bounds: Tensor,
    voronoi: list[shapely.Polygon] | None = None,
) -> Tensor:
    """Power weights whose cells have the ``targets`` areas.

    Damped Newton's method (Kitagawa, Merigot and Thibert, 2019): from the
    Voronoi cells (``w = 0``), a Newton step on the areas is halved until no
    cell shrinks below half the smallest of the targets and the start's areas
    and the area error has fallen by at least half the step's fraction; this
    converges for any distinct sites and positive targets.

    Args:
        sites: `r x 2` distinct sites in the workspace.
        targets: `r` positive areas summing to the workspace's.
        bounds: `2 x 2` workspace rectangle.
        voronoi: The Voronoi cells of ``sites``, where they are already made.

    Returns:
        `r` float64 power weights (m^2), the first one 0.

    Raises:
        RuntimeError: If the areas have not converged after :data:`MAX_STEPS` steps.
    """
    xy = sites.to(torch.float64).numpy()
    goal = targets.to(torch.float64).numpy()
    tolerance = AREA_TOLERANCE * float(goal.sum())
    diagonal = float(np.hypot(*(bounds[1] - bounds[0]).tolist()))

    def areas(w: np.ndarray) -> tuple[np.ndarray, list[shapely.Polygon]]:
        cells = power_cells(sites, torch.from_numpy(w), bounds)
        return np.array([c.area for c in cells]), cells

    weights = np.zeros(len(xy))
    if voronoi is None:
        area, cells = areas(weights)
    else:
        area, cells = np.array([c.area for c in voronoi]), voronoi
    smallest = 0.5 * min(goal.min(), area.min())
    for _ in range(MAX_STEPS):
        gap = goal - area
        if np.abs(gap).max() <= tolerance:
            return torch.from_numpy(weights - weights[0])
        coupling = _edges(cells, xy, 1e-9 * diagonal)
        slope = np.diag(coupling.sum(axis=1)) - coupling  # d area / d w: a graph Laplacian
        step = np.linalg.lstsq(slope, gap, rcond=None)[0]
        size = np.linalg.norm(gap)
        for halvings in range(50):
            fraction = 0.5**halvings
            trial = weights + fraction * step
            trial_area, trial_cells = areas(trial)
            if trial_area.min() >= smallest and (
                np.linalg.norm(goal - trial_area) <= (1 - fraction / 2) * size
            ):
                weights, area, cells = trial, trial_area, trial_cells
                break
        else:
            break
    largest = float(np.abs(goal - area).max())
    if largest <= tolerance:
        return torch.from_numpy(weights - weights[0])
    raise RuntimeError(f"the cells' areas did not converge (largest error {largest:.3g} m^2)")


class WeightedVoronoi(Partition):
    """A power diagram of the robots whose cells' areas follow their weights (module docs).

    Args:
        bounds: `2 x 2` workspace rectangle.
        weights: `r` positive weights of the robots.
        initial_positions: `r x 2` start positions.
        share: ``voronoi`` or ``workspace`` (module docs).
        fixed: Keep the initial cells for the run (as FVP), or follow the
            robots' positions at every request (as DVP).
    """

    def __init__(
        self,
        bounds: Tensor,
        weights: Tensor,
        initial_positions: Tensor,
        share: Share = "voronoi",
        fixed: bool = False,
    ) -> None:
        super().__init__(bounds)
        self.weights = torch.as_tensor(weights, dtype=torch.float64)
        if self.weights.ndim != 1 or not bool((self.weights > 0).all()):
            raise ValueError(f"robot weights must be positive, got {self.weights.tolist()}")
        validate_sites(initial_positions, self.bounds)
        if len(initial_positions) != len(self.weights):
            raise ValueError(f"{len(self.weights)} weights for {len(initial_positions)} robots")
        self.share, self.fixed = share, fixed
        self._initial = torch.as_tensor(initial_positions, dtype=torch.float64).clone()
        self._last: tuple[Tensor, Tensor] | None = None

    def sites(self, positions: Tensor) -> Tensor:
        """The initial positions (``fixed``) or ``positions`` themselves, validated."""
        positions = torch.as_tensor(positions, dtype=torch.float64)
        if positions.shape != self._initial.shape:
            raise ValueError(
                f"expected positions for {len(self._initial)} robots, got {tuple(positions.shape)}"
            )
        if self.fixed:
            return self._initial.clone()
        validate_sites(positions, self.bounds)
        return positions

    def targets(self, voronoi: list[shapely.Polygon]) -> Tensor:
        """`r` areas the cells should have, given the sites' ``voronoi`` cells."""
        if self.share == "workspace":
            base = torch.ones_like(self.weights)
        else:
            base = torch.tensor([c.area for c in voronoi], dtype=torch.float64)
        wanted = base * self.weights
        area = float((self.bounds[1] - self.bounds[0]).prod())
        return wanted * (area / wanted.sum())

    def power_weights(self, positions: Tensor) -> Tensor:
        """`r` power weights of the cells for ``positions`` (the last ones are reused)."""
        sites = self.sites(positions)
        if self._last is not None and torch.equal(self._last[0], sites):
            return self._last[1]
        if bool((self.weights == self.weights[0]).all()) and self.share == "voronoi":
            power = torch.zeros_like(self.weights)  # the Voronoi cells, exactly
        else:
            voronoi = voronoi_cells(sites, self.bounds)
            power = balanced_weights(sites, self.targets(voronoi), self.bounds, voronoi)
        self._last = (sites.clone(), power)
        return power

    def labels(self, positions: Tensor, points: Tensor) -> Tensor:
        """The cell of each point: least power distance, ties to the lowest index."""
        power = self.power_weights(positions)
        return nearest_site(self.sites(positions), points, power)

    def cells(self, positions: Tensor) -> list[shapely.Polygon]:
        """One convex cell per robot, clipped to the workspace."""
        return power_cells(self.sites(positions), self.power_weights(positions), self.bounds)


def robot_weights(team: Sequence[RobotSpec], by: WeightBy) -> Tensor:
    """Each robot's weight: its motion model's ``speed``, or its cost model's budget.

    Raises:
        ValueError: If a robot's motion model has no speed, or the budgets are
            in different units.
    """
    values, units = [], set()
    for i, robot in enumerate(team):
        if by == "speed":
            options = MOTION_MODELS.resolve(robot.motion)
            if "speed" not in options:
                raise ValueError(
                    f"robot {i}'s motion model {robot.motion.name!r} has no speed option: "
                    "weigh the team by battery"
                )
            values.append(float(options["speed"]))
        else:
            cost = COST_MODELS.build(robot.cost)
            values.append(cost.budget)
            units.add(cost.unit)
    if len(units) > 1:
        raise ValueError(f"the robots' budgets are in different units ({', '.join(sorted(units))})")
    return torch.tensor(values, dtype=torch.float64)


def weighted_voronoi(
    bounds: Tensor,
    team: Sequence[Any],
    by: WeightBy = "speed",
    share: Share = "voronoi",
    fixed: Switch = False,
) -> WeightedVoronoi:
    """Voronoi cells weighted by each robot's speed or battery (a power diagram): of the
    start positions for the whole run (``fixed``), or of the positions at every request.

    Args:
        bounds: `2 x 2` workspace rectangle.
        team: The robots' specs (their motion and cost models give the weights).
        by: ``speed`` (the motion model's speed option) or ``battery`` (the
            cost model's budget; every robot's in the same unit).
        share: ``voronoi``: area_i ~ weight_i x its Voronoi cell's area (equal
            weights give the Voronoi cells); ``workspace``: area_i ~ weight_i.
        fixed: Keep the initial cells (as FVP) instead of following the robots (DVP).
    """
    starts = torch.tensor([list(r.start) for r in team], dtype=torch.float64)
    return WeightedVoronoi(bounds, robot_weights(team, by), starts, share, fixed)
