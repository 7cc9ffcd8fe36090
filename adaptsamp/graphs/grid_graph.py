"""The workspace's grid around obstacles: free candidates joined to their 8 neighbours.

On a workspace with obstacles, the grid a robot moves on is its candidates in the
free space, each joined to the (up to) eight nearest grid points around it --
left, right, up, down and the four diagonals -- by the edges that cross no
obstacle. A point the graph must hold that is not a grid point (a start, the
end) joins it as a node of its own, linked to the grid points of its cell (those
within one step on each axis) it can reach in a straight line.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from adaptsamp.graphs.graph import EdgeGraph
from adaptsamp.graphs.obstacles import FreeSpace
from adaptsamp.graphs.roadmap import distinct_points
from adaptsamp.workspace import DTYPE

#: Grid coordinates are matched to this many decimals (metres) when the lattice is read
#: back from the candidates.
DECIMALS = 9
#: The 4 of the 8 neighbour offsets that list each edge once.
OFFSETS = ((1, 0), (0, 1), (1, 1), (1, -1))


def _axis_index(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct grid coordinates of one axis, and each value's index among them."""
    rounded = np.round(values, DECIMALS)
    axis, index = np.unique(rounded, return_inverse=True)
    return axis, index.reshape(-1)


def _step(axis: np.ndarray) -> float:
    return float(np.diff(axis).min()) if axis.size > 1 else 0.0


def grid_graph(candidates: Tensor, free: FreeSpace, fixed: Tensor) -> EdgeGraph:
    """The free candidates of a regular grid, joined to their 8 neighbours around obstacles.

    Args:
        candidates: `n x 2` Tensor of the points of a regular grid (the workspace's
            candidates, row by row; a site's keep only the points inside it).
        free: The free space.
        fixed: `f x 2` Tensor of points the graph must hold (the starts, the end).

    Returns:
        An :class:`EdgeGraph` whose nodes are the free candidates in their order, then
        the distinct ``fixed`` points that are not among them.

    Raises:
        ValueError: If a fixed point is not in the free space, or no candidate is.
    """
    cands = candidates.to(DTYPE)
    # The lattice is read from every candidate: a column the obstacles empty is still one.
    xs, ix = _axis_index(cands[:, 0].numpy())
    ys, iy = _axis_index(cands[:, 1].numpy())
    keep = free.contains(cands)
    nodes = cands[keep]
    if nodes.shape[0] == 0:
        raise ValueError("no candidate lies in the free space")
    ix, iy = ix[keep.numpy()], iy[keep.numpy()]
    count = int(nodes.shape[0])
    at = np.full((xs.size + 2, ys.size + 2), -1, dtype=np.int64)  # padded: no bounds checks
    at[ix + 1, iy + 1] = np.arange(count)
    pairs = []
    for dx, dy in OFFSETS:
        other = at[ix + 1 + dx, iy + 1 + dy]
        has = other >= 0
        pairs.append(np.stack([np.arange(count)[has], other[has]], axis=1))
    edges = torch.as_tensor(np.concatenate(pairs), dtype=torch.long)

    extra = []
    for p in distinct_points(fixed):
        if not bool(free.contains(p.unsqueeze(0))[0]):
            raise ValueError(f"the point {p.tolist()} is inside an obstacle")
        if not bool((nodes == p).all(dim=-1).any()):
            extra.append(p)
    sx, sy = _step(xs), _step(ys)
    links = []
    for k, p in enumerate(extra):
        near = (nodes[:, 0] - p[0]).abs() <= sx + 1e-9
        near &= (nodes[:, 1] - p[1]).abs() <= sy + 1e-9
        index = near.nonzero().reshape(-1)
        links.append(torch.stack([index, torch.full_like(index, len(nodes) + k)], dim=1))
    if extra:
        nodes = torch.cat([nodes, torch.stack(extra)])
        edges = torch.cat([edges, *links])
    if edges.shape[0]:
        edges = edges[free.segments_free(nodes[edges[:, 0]], nodes[edges[:, 1]])]
    return EdgeGraph(nodes, edges)
