"""The graph kinds: the grid (straight legs, or 8 neighbours around obstacles) and the
probabilistic roadmap -- connected, the same for a seed, joined to nearest neighbours, and
no edge through an obstacle."""

from __future__ import annotations

import pytest
import torch
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from adaptsamp.graphs import GRAPHS, EdgeGraph, FreeSpace, StraightGraph, obstacle_polygons
from adaptsamp.workspace import Workspace

BOUNDS = torch.tensor([[0.0, 0.0], [10.0, 10.0]], dtype=torch.float64)
WS = Workspace((0.0, 10.0), (0.0, 10.0), 1.0)
#: A wall across the middle with a gap at the top, and a block in the lower right.
WALL = [[4.5, 0.0], [5.5, 0.0], [5.5, 8.0], [4.5, 8.0]]
BLOCK = [[7.2, 1.2], [8.8, 1.2], [8.8, 2.8], [7.2, 2.8]]
START = torch.tensor([[1.0, 1.0]], dtype=torch.float64)
END = torch.tensor([9.0, 1.0], dtype=torch.float64)


def _free(*rings) -> FreeSpace:
    return FreeSpace(BOUNDS, obstacle_polygons(list(rings or [WALL, BLOCK]), BOUNDS))


def _build(spec, free=None, starts=START, end=END, seed=0):
    context = dict(bounds=BOUNDS, candidates=WS.candidates(), free=free, starts=starts)
    return GRAPHS.build(spec, **context, end=end, seed=seed)


def _components(graph: EdgeGraph) -> int:
    return int(connected_components(graph._matrix, directed=False)[0])


def _crossing(graph: EdgeGraph, free: FreeSpace) -> int:
    a, b = graph.nodes[graph.edges[:, 0]], graph.nodes[graph.edges[:, 1]]
    return int((~free.segments_free(a, b)).sum())


def test_the_grid_without_obstacles_is_the_straight_graph_of_the_candidates():
    graph = _build("grid")
    assert isinstance(graph, StraightGraph)
    assert torch.equal(graph.nodes, WS.candidates())


def test_the_grid_around_obstacles_joins_free_candidates_to_8_neighbours():
    free = _free()
    graph = _build("grid", free)
    assert isinstance(graph, EdgeGraph)
    cands = WS.candidates()
    assert torch.equal(
        graph.nodes, cands[free.contains(cands)]
    )  # the start and end are grid points
    assert _crossing(graph, free) == 0
    assert _components(graph) == 1
    # A grid point in the open has its 8 neighbours; one beside the wall has fewer.
    assert graph.neighbors(graph.nearest(torch.tensor([2.0, 5.0]))).numel() == 8
    beside = graph.nearest(torch.tensor([4.0, 5.0]))
    neighbors = graph.nodes[graph.neighbors(beside)]
    assert (neighbors[:, 0] <= 4.0).all() and neighbors.shape[0] == 5
    # Every edge is one grid step along an axis or a diagonal.
    lengths = (graph.nodes[graph.edges[:, 0]] - graph.nodes[graph.edges[:, 1]]).norm(dim=-1)
    assert set(torch.round(lengths, decimals=6).tolist()) == {1.0, round(2**0.5, 6)}


def test_the_grid_route_goes_around_the_wall():
    free = _free()
    graph = _build("grid", free)
    a, b = graph.nearest(START[0]), graph.nearest(END)
    assert free.path_free(graph.polyline([a, b]))
    # Over the wall's top: (1, 1) to (4, 8) is 3 diagonal and 4 straight steps, along the
    # top edge to (6, 8) 2 steps, and down to (9, 1) as up; 8 m straight through the wall.
    assert float(graph.distances(a)[b]) == pytest.approx(2 * (4 + 3 * 2**0.5) + 2)
    assert {(5.0, 8.0)} <= {tuple(p) for p in graph.polyline([a, b]).tolist()}


def test_a_start_off_the_grid_joins_the_grid_as_a_node_of_its_own():
    free = _free()
    start = torch.tensor([[1.5, 2.5]], dtype=torch.float64)
    graph = _build("grid", free, starts=start)
    node = graph.nearest(start[0])
    assert torch.equal(graph.nodes[node], start[0]) and node == graph.num_nodes - 1
    assert graph.nodes[graph.neighbors(node)].tolist() == [[1, 2], [2, 2], [1, 3], [2, 3]]


def test_the_roadmap_holds_the_starts_and_the_end_first():
    starts = torch.tensor([[1.0, 1.0], [1.0, 9.0], [1.0, 1.0]], dtype=torch.float64)
    graph = _build({"name": "roadmap", "nodes": 50}, starts=starts)
    assert graph.num_nodes == 2 + 1 + 50  # the repeated start once
    assert graph.nodes[:3].tolist() == [[1.0, 1.0], [1.0, 9.0], [9.0, 1.0]]


@pytest.mark.parametrize("obstacles", [False, True])
def test_the_roadmap_is_connected(obstacles):
    graph = _build("roadmap", _free() if obstacles else None)
    assert graph.num_nodes == 402
    assert _components(graph) == 1


def test_the_roadmap_is_the_same_for_a_seed_and_differs_across_seeds():
    free = _free()
    a, b, c = (_build("roadmap", free, seed=s) for s in (5, 5, 6))
    assert torch.equal(a.nodes, b.nodes) and torch.equal(a.edges, b.edges)
    assert not torch.equal(a.nodes[2:], c.nodes[2:])


def test_the_roadmap_joins_each_node_to_its_k_nearest():
    k = 7
    graph = _build({"name": "roadmap", "nodes": 120, "neighbors": k})
    points = graph.nodes.numpy()
    _, index = cKDTree(points).query(points, k=k + 1)
    expected = {(min(i, int(j)), max(i, int(j))) for i in range(len(points)) for j in index[i][1:]}
    assert {tuple(e) for e in graph.edges.tolist()} == expected
    degrees = torch.tensor([graph.neighbors(i).numel() for i in range(graph.num_nodes)])
    assert int(degrees.min()) >= k


def test_no_roadmap_edge_crosses_an_obstacle():
    free = _free()
    graph = _build({"name": "roadmap", "nodes": 600, "neighbors": 30}, free)
    assert _crossing(graph, free) == 0
    assert bool(free.contains(graph.nodes).all())
    # Nearest pairs that would cross were there: the wall cut them.
    unfiltered = _build({"name": "roadmap", "nodes": 600, "neighbors": 30}, None)
    assert _crossing(unfiltered, free) > 0


def test_a_roadmap_with_no_path_from_the_start_to_the_end_is_refused():
    closed = [[4.5, 0.0], [5.5, 0.0], [5.5, 10.0], [4.5, 10.0]]
    with pytest.raises(ValueError, match=r"no path on the graph from robot 0's start \[1.0, 1.0\]"):
        _build("roadmap", _free(closed))
    with pytest.raises(ValueError, match="move the end or the obstacles"):
        _build("grid", _free(closed))
    # Without an end there is nothing to reach.
    assert _build("roadmap", _free(closed), end=None).num_nodes == 401


def test_a_start_inside_an_obstacle_is_refused():
    inside = torch.tensor([[5.0, 5.0]], dtype=torch.float64)
    for name in ("grid", "roadmap"):
        with pytest.raises(ValueError, match=r"\[5.0, 5.0\] is inside an obstacle"):
            _build(name, _free(), starts=inside)


def test_the_roadmaps_options_are_bounded():
    with pytest.raises(Exception, match="less than or equal to 20000"):
        GRAPHS.component({"name": "roadmap", "nodes": 20001})
    with pytest.raises(Exception, match="greater than 0"):
        GRAPHS.component({"name": "roadmap", "neighbors": 0})
