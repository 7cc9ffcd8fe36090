"""A probabilistic roadmap: random free points joined to their nearest neighbours.

The roadmap's nodes are the fixed points (the robots' starts, then the end, each
once) followed by ``nodes`` points drawn uniformly over the free space (rejection
sampling in the workspace's rectangle, from a ``numpy`` generator seeded by the
run). Each node is joined to its ``neighbors`` nearest nodes (Euclidean; the union
over both ends, so the graph is undirected), and an edge that would cross an
obstacle is left out (:meth:`~adaptsamp.graphs.obstacles.FreeSpace.segments_free`).
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial import cKDTree
from torch import Tensor

from adaptsamp.graphs.graph import EdgeGraph
from adaptsamp.graphs.obstacles import FreeSpace
from adaptsamp.workspace import DTYPE

#: How many rounds of rejection sampling a roadmap draws before it gives up on a free
#: space too small to hold its nodes.
MAX_DRAWS = 1_000


def distinct_points(points: Tensor) -> Tensor:
    """The `m x 2` rows of `k x 2` ``points`` with the repeats left out, in order."""
    kept: list[Tensor] = []
    for p in points.to(DTYPE):
        if not any(torch.equal(p, q) for q in kept):
            kept.append(p)
    if not kept:
        return points.to(DTYPE).reshape(0, 2)
    return torch.stack(kept)


def free_samples(
    bounds: Tensor, free: FreeSpace | None, count: int, generator: np.random.Generator
) -> Tensor:
    """`count x 2` points uniform over the free space (the rectangle of `2 x 2` ``bounds``
    minus the obstacles of ``free``, if any).

    Raises:
        ValueError: If rejection sampling finds too few free points (a free space that
            is a sliver of the rectangle).
    """
    lo, hi = bounds.to(DTYPE).numpy()
    box_area = float(np.prod(hi - lo))
    fraction = 1.0 if free is None else max(free.area / box_area, 1e-9)
    found: list[np.ndarray] = []
    have = 0
    for _ in range(MAX_DRAWS):
        if have >= count:
            break
        want = count - have
        batch = generator.uniform(lo, hi, size=(int(want / fraction * 1.1) + 16, 2))
        if free is not None:
            batch = batch[free.contains(torch.from_numpy(batch)).numpy()]
        found.append(batch[:want])
        have += len(found[-1])
    if have < count:
        raise ValueError(
            f"found {have} of {count} free points in {MAX_DRAWS} draws: the free space is "
            "too small a part of the workspace"
        )
    drawn = np.concatenate(found) if found else np.zeros((0, 2))
    return torch.as_tensor(drawn, dtype=DTYPE)


def nearest_pairs(points: Tensor, neighbors: int) -> Tensor:
    """`e x 2` long Tensor: each point of `n x 2` ``points`` with each of its ``neighbors``
    nearest others, each pair once (lower index first), sorted."""
    n = int(points.shape[0])
    k = min(neighbors, n - 1)
    if k <= 0:
        return torch.zeros(0, 2, dtype=torch.long)
    tree = cKDTree(points.numpy())
    # One more than k: the point itself is among its nearest (at distance 0).
    _, index = tree.query(points.numpy(), k=k + 1)
    index = np.asarray(index).reshape(n, k + 1)
    pairs: set[tuple[int, int]] = set()
    for i in range(n):
        others = [int(j) for j in index[i] if int(j) != i][:k]
        pairs.update((min(i, j), max(i, j)) for j in others)
    return torch.as_tensor(sorted(pairs), dtype=torch.long).reshape(-1, 2)


def roadmap_graph(
    bounds: Tensor,
    fixed: Tensor,
    nodes: int,
    neighbors: int,
    seed: int,
    free: FreeSpace | None = None,
) -> EdgeGraph:
    """A probabilistic roadmap over the free space.

    Args:
        bounds: `2 x 2` Tensor of the workspace rectangle.
        fixed: `f x 2` Tensor of the points the roadmap must hold (the starts and the
            end), in the free space; repeats are kept once.
        nodes: How many random points to draw.
        neighbors: How many nearest nodes each node is joined to.
        seed: The seed of the random points.
        free: The free space, or None for the whole rectangle.

    Returns:
        An :class:`EdgeGraph` whose first nodes are the distinct ``fixed`` points in
        order, then the random ones.

    Raises:
        ValueError: If a fixed point is not in the free space.
    """
    fixed = distinct_points(fixed)
    if free is not None and fixed.shape[0]:
        inside = free.contains(fixed)
        if not bool(inside.all()):
            p = fixed[int((~inside).nonzero()[0])].tolist()
            raise ValueError(f"the point {p} is inside an obstacle")
    generator = np.random.default_rng(seed)
    points = torch.cat([fixed, free_samples(bounds, free, nodes, generator)])
    edges = nearest_pairs(points, neighbors)
    if free is not None and edges.shape[0]:
        edges = edges[free.segments_free(points[edges[:, 0]], points[edges[:, 1]])]
    return EdgeGraph(points, edges)
