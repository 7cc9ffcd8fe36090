"""The graph kinds by name: the workspace's grid, and a probabilistic roadmap.

A graph is built per run by the engine, which supplies what it is built on (the
registry's context): the workspace's ``bounds`` (`2 x 2`), its ``candidates``
(`n x 2`), its ``free`` space (a :class:`~adaptsamp.graphs.obstacles.FreeSpace`, or
None for a workspace without obstacles), the robots' ``starts`` (`r x 2`), the
``end`` every robot must reach (`2`, or None) and the run's ``seed`` (for a graph
drawn at random). Every graph holds a route from each start to the end; one that
does not is refused (a ``ValueError`` saying which start, which the config locates
at the key naming the graph).
"""

from __future__ import annotations

from typing import Annotated

import torch
from torch import Tensor

from adaptsamp.graphs.graph import EdgeGraph, MotionGraph, StraightGraph
from adaptsamp.graphs.grid_graph import grid_graph
from adaptsamp.graphs.obstacles import FreeSpace
from adaptsamp.graphs.roadmap import roadmap_graph
from adaptsamp.options import Count, Interval
from adaptsamp.registry import Registry
from adaptsamp.workspace import DTYPE

#: The most random nodes a roadmap may draw.
MAX_ROADMAP_NODES = 20_000
#: The most neighbours a roadmap's node may be joined to.
MAX_ROADMAP_NEIGHBORS = 100

#: How many random nodes a roadmap draws: [1, 20000].
RoadmapNodes = Annotated[Count, Interval(le=MAX_ROADMAP_NODES)]
#: How many nearest nodes each roadmap node is joined to: [1, 100].
RoadmapNeighbors = Annotated[Count, Interval(le=MAX_ROADMAP_NEIGHBORS)]


def _fixed(starts: Tensor, end: Tensor | None) -> Tensor:
    """`f x 2`: the starts, then the end (if any)."""
    points = [starts.to(DTYPE).reshape(-1, 2)]
    if end is not None:
        points.append(end.to(DTYPE).reshape(1, 2))
    return torch.cat(points)


def check_reaches(graph: MotionGraph, starts: Tensor, end: Tensor | None, hint: str) -> None:
    """Refuse a graph on which a start cannot reach the end.

    Args:
        graph: The graph.
        starts: `r x 2` Tensor of the robots' starts (each at its nearest node).
        end: `2` Tensor of the end, or None (nothing to check).
        hint: What to change, said after the problem.

    Raises:
        ValueError: Naming the first start that cannot reach the end.
    """
    if end is None:
        return
    target = graph.nearest(end)
    for i, start in enumerate(starts.to(DTYPE).reshape(-1, 2)):
        source = graph.nearest(start)
        if not bool(torch.isfinite(graph.distances(source)[target])):
            raise ValueError(
                f"no path on the graph from robot {i}'s start {start.tolist()} to the end "
                f"{end.to(DTYPE).tolist()} (obstacles cut them apart){hint}"
            )


def grid(
    bounds: Tensor,
    candidates: Tensor,
    free: FreeSpace | None,
    starts: Tensor,
    end: Tensor | None,
    seed: int,
) -> MotionGraph:
    """The workspace's grid: straight legs between any two candidates, as the reference
    study moves; around obstacles, the free candidates joined to their 8 neighbours.

    Args:
        bounds: `2 x 2` Tensor of the workspace rectangle.
        candidates: `n x 2` Tensor of the workspace's candidates.
        free: The free space, or None (no obstacles: the complete graph of straight legs).
        starts: `r x 2` Tensor of the robots' starts (added as nodes around obstacles).
        end: `2` Tensor of where every robot must end, or None.
        seed: Unused (the grid is not drawn at random).
    """
    if free is None:
        return StraightGraph(candidates)
    graph = grid_graph(candidates, free, _fixed(starts, end))
    check_reaches(graph, starts, end, ": move the end or the obstacles")
    return graph


def roadmap(
    bounds: Tensor,
    candidates: Tensor,
    free: FreeSpace | None,
    starts: Tensor,
    end: Tensor | None,
    seed: int,
    nodes: RoadmapNodes = 400,
    neighbors: RoadmapNeighbors = 20,
) -> EdgeGraph:
    """A probabilistic roadmap: random points of the free space, the starts and the end,
    each joined to its nearest nodes by the edges that cross no obstacle.

    Args:
        bounds: `2 x 2` Tensor of the workspace rectangle.
        candidates: `n x 2` Tensor of the workspace's candidates (unused: the nodes are
            drawn).
        free: The free space, or None (no obstacles).
        starts: `r x 2` Tensor of the robots' starts (the first nodes).
        end: `2` Tensor of where every robot must end (the node after the starts), or
            None.
        seed: The seed of the random nodes (the run's).
        nodes: How many random points the roadmap draws, in [1, 20000].
        neighbors: How many nearest nodes each node is joined to, in [1, 100] (an
            edge joins two nodes if either is among the other's nearest).
    """
    graph = roadmap_graph(bounds, _fixed(starts, end), nodes, neighbors, seed, free)
    check_reaches(graph, starts, end, ": give the roadmap more nodes or neighbors")
    return graph


#: Graph kinds: factories called with the engine's ``bounds``, ``candidates``, ``free``,
#: ``starts``, ``end`` and ``seed``, then their options (``graph: {name: roadmap}``).
GRAPHS: Registry[MotionGraph] = Registry(
    "graph", context=("bounds", "candidates", "free", "starts", "end", "seed"), base=MotionGraph
)
GRAPHS.add("grid", grid)
GRAPHS.add("roadmap", roadmap)
#: The graph a robot moves on unless its config names one.
DEFAULT_GRAPH = "grid"
