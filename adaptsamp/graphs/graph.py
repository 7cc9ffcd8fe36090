"""The graph a robot moves on: nodes it may plan to, and the routes between them.

A planner plans over a :class:`MotionGraph`: its `n x 2` :attr:`~MotionGraph.nodes`,
the shortest-path length between any two of them (:meth:`MotionGraph.distances`)
and the route that realises it (:meth:`MotionGraph.route`, a node sequence; the
robot travels it as a polyline, :meth:`MotionGraph.polyline`). Two kinds:

- :class:`StraightGraph`, the complete graph of straight legs: any node to any
  other in a straight line (the workspace's grid as the reference study moves on
  it; distances are computed on demand, so a site of 10,000 candidates costs
  nothing until asked).
- :class:`EdgeGraph`, nodes and undirected edges with lengths (a roadmap, a grid
  around obstacles): routes are Dijkstra's shortest paths along the edges
  (:func:`scipy.sparse.csgraph.dijkstra`), each source's row computed once.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np
import torch
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from torch import Tensor

from adaptsamp.workspace import DTYPE


class MotionGraph(ABC):
    """Nodes a robot may plan to and the shortest routes between them.

    Args:
        nodes: `n x 2` Tensor of node positions (metres).
    """

    def __init__(self, nodes: Tensor) -> None:
        if nodes.ndim != 2 or nodes.shape[-1] != 2 or nodes.shape[0] == 0:
            raise ValueError(f"nodes must be a non-empty n x 2 Tensor, got {tuple(nodes.shape)}")
        self.nodes = nodes.to(DTYPE)

    @property
    def num_nodes(self) -> int:
        """How many nodes the graph has."""
        return int(self.nodes.shape[0])

    @abstractmethod
    def distances(self, source: int) -> Tensor:
        """`n` Tensor of shortest-route lengths from node ``source`` (inf: unreachable)."""

    @abstractmethod
    def route(self, source: int, target: int) -> list[int]:
        """The nodes of a shortest route from ``source`` to ``target``, both included.

        Raises:
            ValueError: If ``target`` cannot be reached from ``source``.
        """

    @abstractmethod
    def neighbors(self, node: int) -> Tensor:
        """`k` long Tensor: the nodes one edge away from ``node`` (ascending)."""

    def nearest(self, point: Tensor) -> int:
        """The node nearest to `2` ``point`` (ties: the lowest index)."""
        return int(torch.argmin((self.nodes - point.to(DTYPE)).norm(dim=-1)))

    def polyline(self, waypoints: Sequence[int]) -> Tensor:
        """`k x 2` Tensor: the positions along the routes through ``waypoints`` in turn
        (each route's nodes once; a single waypoint gives its one position)."""
        if len(waypoints) == 0:
            raise ValueError("a polyline needs at least one waypoint")
        path = [int(waypoints[0])]
        for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
            path.extend(self.route(int(a), int(b))[1:])
        return self.nodes[path]

    def length(self, waypoints: Sequence[int]) -> float:
        """Length (m) of the routes through ``waypoints`` in turn."""
        total = 0.0
        for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
            total += float(self.distances(int(a))[int(b)])
        return total


class StraightGraph(MotionGraph):
    """The complete graph of straight legs: any node to any other, Euclidean lengths.

    Args:
        nodes: `n x 2` Tensor of node positions (the workspace's candidates).
    """

    def distances(self, source: int) -> Tensor:
        """`n` Euclidean distances from node ``source``."""
        return (self.nodes - self.nodes[source]).norm(dim=-1)

    def route(self, source: int, target: int) -> list[int]:
        """``[source, target]`` (``[source]`` if they are the same node)."""
        return [source] if source == target else [source, target]

    def neighbors(self, node: int) -> Tensor:
        """Every other node."""
        every = torch.arange(self.num_nodes)
        return every[every != node]


class EdgeGraph(MotionGraph):
    """Nodes joined by undirected straight edges; routes are shortest paths along them.

    Args:
        nodes: `n x 2` Tensor of node positions.
        edges: `e x 2` long Tensor of node pairs (each once, either order; no loops).
    """

    def __init__(self, nodes: Tensor, edges: Tensor) -> None:
        super().__init__(nodes)
        edges = edges.to(torch.long).reshape(-1, 2)
        n = self.num_nodes
        if edges.numel() and (int(edges.min()) < 0 or int(edges.max()) >= n):
            raise ValueError(f"edges must join nodes 0 to {n - 1}")
        if bool((edges[:, 0] == edges[:, 1]).any()):
            raise ValueError("an edge joins a node to itself")
        a, b = edges[:, 0].numpy(), edges[:, 1].numpy()
        lengths = (self.nodes[edges[:, 0]] - self.nodes[edges[:, 1]]).norm(dim=-1).numpy()
        # Zero-length edges (two nodes at one place) must survive the sparse matrix.
        lengths = np.maximum(lengths, 1e-300)
        self.edges = edges
        self._matrix = csr_matrix(
            (np.concatenate([lengths, lengths]), (np.concatenate([a, b]), np.concatenate([b, a]))),
            shape=(n, n),
        )
        self._rows: dict[int, tuple[Tensor, np.ndarray]] = {}

    def _row(self, source: int) -> tuple[Tensor, np.ndarray]:
        row = self._rows.get(source)
        if row is None:
            dist, pred = dijkstra(self._matrix, indices=source, return_predecessors=True)
            dist[source] = 0.0
            row = self._rows[source] = (torch.as_tensor(dist, dtype=DTYPE), pred)
        return row

    def distances(self, source: int) -> Tensor:
        """`n` shortest-path lengths from ``source`` along the edges (inf: unreachable)."""
        return self._row(source)[0]

    def route(self, source: int, target: int) -> list[int]:
        """The shortest path's nodes from ``source`` to ``target`` along the edges."""
        dist, pred = self._row(source)
        if not bool(torch.isfinite(dist[target])):
            raise ValueError(f"node {target} cannot be reached from node {source}")
        path = [target]
        while path[-1] != source:
            path.append(int(pred[path[-1]]))
        return path[::-1]

    def neighbors(self, node: int) -> Tensor:
        """The nodes one edge away from ``node``."""
        m = self._matrix
        return torch.as_tensor(
            np.sort(m.indices[m.indptr[node] : m.indptr[node + 1]]), dtype=torch.long
        )
