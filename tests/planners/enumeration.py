"""Shared helpers of the planners' tests: exhaustive enumeration of small graphs' paths."""

from __future__ import annotations

from adaptsamp.planners import PathBuilder, PlannedPath, PlanRequest


def enumerate_paths(request: PlanRequest, depth: int) -> list[PlannedPath]:
    """Every feasible path of 1 to ``depth`` waypoints over the graph's neighbours."""
    builder = PathBuilder(request)
    frontier = [builder.root()]
    every: list[PlannedPath] = []
    for _ in range(depth):
        frontier = [
            builder.extend(p, int(n)) for p in frontier for n in builder.next_nodes(p).tolist()
        ]
        every.extend(frontier)
    return every


def best_score(request: PlanRequest, depth: int, homeward: bool = False) -> float:
    """The best information of any feasible path of up to ``depth`` waypoints."""
    paths = enumerate_paths(request, depth)
    return float(PathBuilder(request).score(paths, homeward=homeward).max())


def score_of(request: PlanRequest, plan: list[int], homeward: bool = False) -> float:
    """The information of the path through ``plan``."""
    builder = PathBuilder(request)
    return float(builder.score([builder.through(plan)], homeward=homeward)[0])


def corner_request(**options):
    """The 3 x 3 grid (edges 0.5 m) from (0, 0) to (1, 1) with a budget of exactly 2 m:
    the feasible complete paths are the six monotone staircases."""
    from adaptsamp.testing.planners import grid_graph, sample_request

    return sample_request(grid_graph(3), budget=2.0, **options)


def best_staircase(request: PlanRequest) -> tuple[list[int], float]:
    """The most informative of the complete (4-waypoint) feasible paths."""
    paths = [p for p in enumerate_paths(request, 4) if len(p.waypoints) == 4]
    scores = PathBuilder(request).score(paths)
    best = int(scores.argmax())
    return list(paths[best].waypoints), float(scores[best])
