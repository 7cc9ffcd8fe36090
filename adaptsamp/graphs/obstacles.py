"""Obstacles in the workspace: the free space a robot moves in, and what crosses it.

A workspace's free space is its rectangle (or a site's polygon) minus the union of
its obstacles, each a simple polygon (``workspace: {obstacles: [[[x, y], ...],
...]}``). An obstacle is an open set: a point on its boundary is free, and a
straight segment is free when it lies in the free space, boundaries included --
a robot may run along a wall or touch a corner, never pass through one, nor
between two obstacles that share an edge (their union is one wall).

:class:`FreeSpace` answers the graphs' questions with Shapely 2's vectorised
predicates on a prepared polygon: which points are free (:meth:`FreeSpace.contains`),
whether a segment is (:meth:`FreeSpace.segment_free`, and for many segments at once
:meth:`FreeSpace.segments_free`), whether a polyline is (:meth:`FreeSpace.path_free`).
:func:`obstacle_polygons` checks a config's obstacles, one :class:`LocatedError`
naming the obstacle (and the vertex) that is wrong.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
import torch
from torch import Tensor

from adaptsamp.located import LocatedError
from adaptsamp.workspace import DTYPE

#: The most obstacles a workspace may have, and the most vertices they may have together.
MAX_OBSTACLES = 10_000
MAX_OBSTACLE_VERTICES = 100_000


class FreeSpace:
    """Where a robot may be: a region minus its obstacles.

    Args:
        bounds: `2 x 2` Tensor ``[[x_lo, y_lo], [x_hi, y_hi]]`` of the workspace.
        obstacles: The obstacles, valid Shapely polygons (see :func:`obstacle_polygons`).
        region: The region the obstacles are cut out of (a site's polygon, whose holes
            are then obstacles as well); None: the rectangle of ``bounds``.

    Attributes:
        polygon: The free space, a Shapely (multi)polygon, boundaries included.
        obstacles: The obstacles as given.
    """

    def __init__(
        self,
        bounds: Tensor,
        obstacles: Sequence[shapely.Polygon] = (),
        region: shapely.Polygon | None = None,
    ) -> None:
        lo, hi = bounds.to(DTYPE).tolist()
        box = shapely.box(lo[0], lo[1], hi[0], hi[1]) if region is None else region
        self.bounds = bounds.to(DTYPE)
        self.obstacles = tuple(obstacles)
        blocked = shapely.union_all(list(self.obstacles)) if self.obstacles else None
        free = box if blocked is None else shapely.difference(box, blocked)
        if free.is_empty or free.area <= 0:
            raise ValueError("the obstacles cover the whole workspace: no free space is left")
        self.polygon = free
        shapely.prepare(self.polygon)

    @property
    def area(self) -> float:
        """Area of the free space (m^2)."""
        return float(self.polygon.area)

    def contains(self, points: Tensor) -> Tensor:
        """`n` bool Tensor: whether each of the `n x 2` ``points`` is free (an obstacle's
        boundary is)."""
        xy = points.detach().to(DTYPE).reshape(-1, 2).numpy()
        inside = shapely.intersects_xy(self.polygon, xy[:, 0], xy[:, 1])
        return torch.from_numpy(np.asarray(inside, dtype=bool))

    def blocking(self, point: Sequence[float]) -> int | None:
        """The index of the first obstacle that takes ``point`` out of the free space
        (its interior holds it, or it lies where an obstacle's boundary meets the
        workspace's), or None if the point is free (:meth:`contains`)."""
        p = shapely.Point(float(point[0]), float(point[1]))
        if self.polygon.intersects(p):
            return None
        for i, obstacle in enumerate(self.obstacles):
            if obstacle.intersects(p):
                return i
        return None

    def segments_free(self, starts: Tensor, ends: Tensor) -> Tensor:
        """`m` bool Tensor: whether each straight segment from `m x 2` ``starts`` to
        `m x 2` ``ends`` lies in the free space (a zero-length one: its point does)."""
        a = starts.detach().to(DTYPE).reshape(-1, 2).numpy()
        b = ends.detach().to(DTYPE).reshape(-1, 2).numpy()
        if a.shape != b.shape:
            raise ValueError(f"starts and ends differ in shape: {a.shape} and {b.shape}")
        out = np.empty(a.shape[0], dtype=bool)
        point = (a == b).all(axis=1)
        if point.any():
            out[point] = shapely.intersects_xy(self.polygon, a[point, 0], a[point, 1])
        line = ~point
        if line.any():
            coords = np.stack([a[line], b[line]], axis=1)
            out[line] = shapely.covers(self.polygon, shapely.linestrings(coords))
        return torch.from_numpy(out)

    def segment_free(self, a: Tensor | Sequence[float], b: Tensor | Sequence[float]) -> bool:
        """Whether the straight segment from `2` ``a`` to `2` ``b`` lies in the free space."""
        ta = torch.as_tensor(a, dtype=DTYPE).reshape(1, 2)
        tb = torch.as_tensor(b, dtype=DTYPE).reshape(1, 2)
        return bool(self.segments_free(ta, tb)[0])

    def path_free(self, polyline: Tensor) -> bool:
        """Whether every leg of the `k x 2` ``polyline`` lies in the free space."""
        if polyline.shape[0] < 2:
            return bool(self.contains(polyline).all())
        return bool(self.segments_free(polyline[:-1], polyline[1:]).all())


def obstacle_polygons(rings: Sequence[Sequence[Sequence[float]]], bounds: Tensor) -> list[Any]:
    """The Shapely polygons of a config's obstacles, each checked.

    Args:
        rings: One ring of ``[x, y]`` vertices (metres) per obstacle, open or closed.
        bounds: `2 x 2` Tensor of the workspace rectangle every vertex must lie in.

    Raises:
        LocatedError: At ``(k,)`` or ``(k, i)`` (obstacle ``k``, vertex ``i``): a vertex
            that is not two finite numbers or lies outside the workspace, a ring of
            fewer than three distinct vertices, one that crosses itself or has no area.
    """
    if len(rings) > MAX_OBSTACLES:
        raise LocatedError((), f"{len(rings):,} obstacles, more than {MAX_OBSTACLES:,}")
    lo, hi = bounds.to(DTYPE).tolist()
    polygons = []
    total = 0
    for k, ring in enumerate(rings):
        total += len(ring)
        if total > MAX_OBSTACLE_VERTICES:
            raise LocatedError(
                (k,), f"the obstacles have more than {MAX_OBSTACLE_VERTICES:,} vertices"
            )
        points = []
        for i, p in enumerate(ring):
            if len(p) != 2 or not all(
                isinstance(v, int | float) and not isinstance(v, bool) for v in p
            ):
                raise LocatedError((k, i), f"a vertex is [x, y] in metres, got {p!r}", p)
            x, y = float(p[0]), float(p[1])
            if not (math.isfinite(x) and math.isfinite(y)):
                raise LocatedError((k, i), f"[{x}, {y}] is not a finite point", list(p))
            if not (lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]):
                raise LocatedError(
                    (k, i),
                    f"[{x:g}, {y:g}] is outside the workspace "
                    f"(x in [{lo[0]:g}, {hi[0]:g}], y in [{lo[1]:g}, {hi[1]:g}])",
                    list(p),
                )
            points.append((x, y))
        if points and points[0] == points[-1]:
            points = points[:-1]
        if len(set(points)) < 3:
            raise LocatedError(
                (k,), "an obstacle is a polygon: give at least 3 distinct [x, y] vertices", ring
            )
        polygon = shapely.Polygon(points)
        if not shapely.MultiPoint(points).convex_hull.area > 0:
            raise LocatedError((k,), "the polygon has no area (its vertices are on a line)", ring)
        if not polygon.is_valid:
            raise LocatedError((k,), f"not a simple polygon: {_why_invalid(polygon)}", ring)
        polygons.append(polygon)
    return polygons


def _why_invalid(polygon: shapely.Polygon) -> str:
    """Why ``polygon`` is not valid, in a user's words (where its edges cross)."""
    reason = shapely.is_valid_reason(polygon)
    match = re.search(r"\[\s*([-\d.e+]+)\s+([-\d.e+]+)\s*\]", reason)
    if "intersection" in reason.lower() and match:
        return f"its edges cross at [{float(match.group(1)):g}, {float(match.group(2)):g}]"
    return reason
