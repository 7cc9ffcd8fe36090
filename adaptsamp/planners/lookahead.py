"""The lookahead planner: a beam search a few edges deep over the graph's neighbours."""

from __future__ import annotations

from typing import Annotated

import torch
from pydantic import Field, Strict

from adaptsamp.options import NonNegativeDistance, Switch
from adaptsamp.planners.interface import PLANNERS, Planner, PlanRequest
from adaptsamp.planners.paths import PathBuilder, PlannedPath

#: The deepest a lookahead searches (edges); past a few edges only a beam keeps it in
#: bounds (the paths grow as the neighbours to the depth's power).
MAX_DEPTH = 24
#: The most paths a lookahead keeps per depth.
MAX_BEAM = 10_000
#: A lookahead's depth, in [1, MAX_DEPTH].
Depth = Annotated[int, Strict(), Field(ge=1, le=MAX_DEPTH)]
#: A beam's width, in [1, MAX_BEAM].
BeamWidth = Annotated[int, Strict(), Field(ge=1, le=MAX_BEAM)]


class LookaheadPlanner(Planner):
    """The most informative path of up to ``depth`` waypoints, by a beam search.

    From the robot's node, every path is extended by each allowed neighbour from
    which the end is still reachable within the budget; all the extended paths
    of one depth are scored at once by the information of their measurements
    (a path that takes none is scored by its last waypoint, as greedy scores a
    leg), and the ``beam`` best are kept for the next depth (ties: the order of
    extension, lowest nodes first). The plan is the best path seen at any depth;
    the robot follows its first waypoint and plans again. With a beam at least
    as wide as the number of paths, the search is exhaustive: the plan is the
    best of all feasible paths of up to ``depth`` waypoints.

    On a graph whose edges differ in length (a roadmap), paths of one depth take
    different numbers of measurements, and the longest tend to win whatever
    they measure. ``horizon_m`` makes the search look a distance ahead instead:
    a path is extended until it is at least ``horizon_m`` long (or can go no
    further within the budget, or has ``depth`` waypoints), and the plan is the
    best of those finished paths; the unfinished ones compete in the beam.

    Args:
        depth: How many waypoints (graph edges) ahead to look at most, in [1, 24].
        beam: How many paths to keep at each depth, in [1, 10000].
        homeward: Score each path with the route from its last waypoint to the
            end node after it (the whole trajectory, were the robot to go home
            then), so that a path whose way home crosses unmeasured ground is
            preferred; false: the path's own measurements only.
        horizon_m: Look this far ahead (m of path) rather than a number of edges,
            or None (the default): every depth competes.
    """

    def __init__(
        self,
        depth: Depth = 3,
        beam: BeamWidth = 32,
        homeward: Switch = False,
        horizon_m: NonNegativeDistance | None = None,
    ) -> None:
        self.depth, self.beam, self.homeward = depth, beam, homeward
        self.horizon_m = horizon_m

    def plan(self, request: PlanRequest) -> list[int]:
        """The best path's waypoints, or ``[]`` if no neighbour is reachable."""
        if self.horizon_m is not None:
            return self._plan_to_horizon(request, self.horizon_m)
        builder = PathBuilder(request)
        frontier = [builder.root()]
        best: PlannedPath | None = None
        best_score = -torch.inf
        for _ in range(self.depth):
            children = [
                builder.extend(path, int(node))
                for path in frontier
                for node in builder.next_nodes(path).tolist()
            ]
            if not children:
                break
            scores = builder.score(children, homeward=self.homeward)
            order = torch.argsort(scores, descending=True, stable=True)
            top = int(order[0])
            if float(scores[top]) > best_score:
                best, best_score = children[top], float(scores[top])
            frontier = [children[i] for i in order[: self.beam].tolist()]
        return [] if best is None else list(best.waypoints)

    def _plan_to_horizon(self, request: PlanRequest, horizon: float) -> list[int]:
        """The best path among those that reach ``horizon`` metres (or stop short of it
        at a dead end or at the depth), by a beam over the unfinished ones."""
        builder = PathBuilder(request)
        frontier = [builder.root()]
        frontier_scores = torch.zeros(1, dtype=torch.float64)
        best: PlannedPath | None = None
        best_score = -torch.inf
        for depth in range(1, self.depth + 1):
            children: list[PlannedPath] = []
            finished: list[int] = []  # frontier paths at a dead end: as far as they go
            for i, path in enumerate(frontier):
                nodes = builder.next_nodes(path).tolist()
                if not nodes and path.waypoints:
                    finished.append(i)
                children.extend(builder.extend(path, int(node)) for node in nodes)
            if not children and not finished:
                break
            scores = builder.score(children, homeward=self.homeward)
            done = [
                i
                for i, child in enumerate(children)
                if child.length >= horizon or depth == self.depth
            ]
            pool = [frontier[i] for i in finished] + [children[i] for i in done]
            if pool:
                pool_scores = torch.cat([frontier_scores[finished], scores[done]])
                top = int(torch.argmax(pool_scores))  # the first of equal maxima
                if float(pool_scores[top]) > best_score:
                    best, best_score = pool[top], float(pool_scores[top])
            going = [i for i, child in enumerate(children) if child.length < horizon]
            if not going:
                break
            order = torch.argsort(scores[going], descending=True, stable=True)
            kept = [going[i] for i in order[: self.beam].tolist()]
            frontier, frontier_scores = [children[i] for i in kept], scores[kept]
        return [] if best is None else list(best.waypoints)


PLANNERS.add("lookahead", LookaheadPlanner)
