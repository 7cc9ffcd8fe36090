"""Paths as the planners build them: waypoints, length, measurements, extended leg by leg.

Every planner but greedy compares many paths that share their beginnings (a
tree's branches, a population's routes). A :class:`PathBuilder` extends a
:class:`PlannedPath` by one waypoint at a time, keeping each path's measurements and
the distance carried since its last one, so a leg's measurements are computed
once per path that takes it; it scores batches of paths with the request's
information (grouped by how many measurements they take) and says which nodes a
path may go to next within the budget, the end still reachable.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import torch
from torch import Tensor

from adaptsamp.planners.interface import BUDGET_TOLERANCE, PlanRequest

#: A point as a path keeps it: its coordinates as Python floats.
Point = tuple[float, ...]


@dataclass(frozen=True)
class PlannedPath:
    """A path from the request's start.

    Args:
        waypoints: The nodes after the start, in turn.
        length: Its length (m) along the graph's shortest routes.
        carried: Distance (m) since its last measurement.
        points: The points it measures at, in order (coordinates as floats; a
            planner compares thousands of paths of a few points each, and tensors of
            two numbers cost more than the arithmetic).
    """

    waypoints: tuple[int, ...]
    length: float
    carried: float
    points: tuple[Point, ...]

    @property
    def last(self) -> int | None:
        """Its last waypoint (None: it has none)."""
        return self.waypoints[-1] if self.waypoints else None


class PathBuilder:
    """Extends, checks and scores paths of one request.

    Args:
        request: The robot's request.
    """

    def __init__(self, request: PlanRequest) -> None:
        self.request = request
        graph = request.graph
        self.to_end = (
            torch.zeros(graph.num_nodes, dtype=torch.float64)
            if request.end is None
            else graph.distances(request.end)
        )
        self._to_end: list[float] = self.to_end.tolist()
        self._rows: dict[int, list[float]] = {}
        self._legs: dict[tuple[int, int, float], tuple[tuple[Point, ...], float]] = {}
        self._routes: dict[tuple[int, int], list[Point]] = {}
        self._coordinates: list[Point] = [tuple(p) for p in graph.nodes.tolist()]

    def root(self) -> PlannedPath:
        """The empty path at the start."""
        return PlannedPath((), 0.0, self.request.carried, ())

    def last(self, path: PlannedPath) -> int:
        """Where ``path`` ends: its last waypoint, or the start."""
        return self.request.start if path.last is None else path.last

    def distance(self, source: int, target: int) -> float:
        """The route length (m) from ``source`` to ``target`` (rows kept)."""
        row = self._rows.get(source)
        if row is None:
            row = self._rows[source] = self.request.graph.distances(source).tolist()
        return row[target]

    def leg(self, source: int, target: int, carried: float) -> tuple[tuple[Point, ...], float]:
        """The measurements along the route from ``source`` to ``target`` and the distance
        carried after, for ``carried`` metres since the last measurement before it
        (:meth:`~adaptsamp.graphs.Sensing.points`, in Python floats)."""
        key = (source, target, carried)
        found = self._legs.get(key)
        if found is None:
            found = self._legs[key] = self._measure(source, target, carried)
        return found

    def _measure(self, source: int, target: int, carried: float) -> tuple[tuple[Point, ...], float]:
        sensing = self.request.sensing
        route = self._routes.get((source, target))
        if route is None:
            nodes = self.request.graph.route(source, target)
            route = self._routes[(source, target)] = [self._coordinates[i] for i in nodes]
        if sensing.every_m is None:
            return (route[-1],), 0.0
        step = float(sensing.every_m)
        since = float(carried)
        taken: list[Point] = []
        for a, b in zip(route[:-1], route[1:], strict=True):
            delta = [q - p for p, q in zip(a, b, strict=True)]
            seg = math.sqrt(sum(x * x for x in delta))
            if seg == 0.0:
                continue
            first = step - since
            count = math.floor((seg - first) / step + 1e-9) + 1 if first <= seg + 1e-12 else 0
            if count > 0:
                at = 0.0
                for k in range(count):
                    at = min(first + step * k, seg)
                    share = at / seg
                    taken.append(tuple(p + share * x for p, x in zip(a, delta, strict=True)))
                since = seg - at
            else:
                since += seg
        return tuple(taken), since

    def extend(self, path: PlannedPath, node: int) -> PlannedPath:
        """``path`` with one more waypoint."""
        source = self.last(path)
        length = path.length + self.distance(source, node)
        taken, carried = self.leg(source, node, path.carried)
        return PlannedPath((*path.waypoints, node), length, carried, path.points + taken)

    def through(self, waypoints: Sequence[int]) -> PlannedPath:
        """The path through ``waypoints`` from the start."""
        path = self.root()
        for node in waypoints:
            path = self.extend(path, int(node))
        return path

    def fits(self, path: PlannedPath) -> bool:
        """Whether ``path`` leaves enough budget to reach the end after it."""
        left = self.request.budget - path.length - self._to_end[self.last(path)]
        return left >= -BUDGET_TOLERANCE

    def next_nodes(self, path: PlannedPath) -> Tensor:
        """`k` long Tensor: the allowed neighbours of ``path``'s end it may go to, the end
        still reachable within the budget after them (ascending)."""
        r = self.request
        here = self.last(path)
        options = r.graph.neighbors(here)
        if options.numel() == 0:
            return options
        spent = path.length + r.graph.distances(here)[options] + self.to_end[options]
        ok = r.allowed[options] & (spent <= r.budget + BUDGET_TOLERANCE)
        return options[ok]

    def points(self, path: PlannedPath) -> Tensor:
        """`m x d` Tensor of the points ``path`` measures at."""
        nodes = self.request.graph.nodes
        if not path.points:
            return nodes[:0]
        return torch.tensor(path.points, dtype=nodes.dtype)

    def scored_points(self, path: PlannedPath) -> tuple[Point, ...]:
        """The points ``path`` is scored by: its measurements, or, if it takes none, its
        last waypoint (where the robot would be next, as the greedy planner scores a
        leg too short to measure on)."""
        if path.points or path.last is None:
            return path.points
        return (self._coordinates[path.last],)

    def homeward(self, path: PlannedPath) -> PlannedPath:
        """``path`` followed by the route from its end to the request's end node (itself
        if there is none)."""
        end = self.request.end
        if end is None or self.last(path) == end:
            return path
        return self.extend(path, end)

    def score(self, paths: Sequence[PlannedPath], homeward: bool = False) -> Tensor:
        """`len(paths)` Tensor: each path's information (0 for a path with no points).

        Args:
            paths: The paths.
            homeward: Score each path with the route to the end node after it: the
                whole trajectory the robot would travel if it went home then.
        """
        scores = torch.zeros(len(paths), dtype=torch.float64)
        groups: dict[int, list[int]] = {}
        if homeward:
            paths = [self.homeward(p) for p in paths]
        points = [self.scored_points(p) for p in paths]
        for i, p in enumerate(points):
            if p:
                groups.setdefault(len(p), []).append(i)
        dtype = self.request.graph.nodes.dtype
        for _, members in sorted(groups.items()):
            batch = torch.tensor([points[i] for i in members], dtype=dtype)
            with torch.no_grad():
                values = self.request.information(batch).to(torch.float64).reshape(-1)
            scores[torch.tensor(members)] = values
        return scores
