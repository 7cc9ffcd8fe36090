"""Where a robot measures along its path: at its waypoints, or every so many metres."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from adaptsamp.options import Distance
from adaptsamp.workspace import DTYPE


@dataclass(frozen=True)
class Sensing:
    """Where measurements are taken along a path (``sensing: {every_m: 0.2}``).

    Args:
        every_m: Measure every ``every_m`` metres of path, in (0, 1e7]: the
            distance since the last measurement is carried from one leg to the
            next, so the spacing holds across waypoints. None (the default):
            measure at each waypoint only, as the reference study does.
    """

    every_m: Distance | None = None

    def __post_init__(self) -> None:
        if self.every_m is not None and not (math.isfinite(self.every_m) and self.every_m > 0):
            raise ValueError(f"every_m must be a finite number > 0, got {self.every_m!r}")

    @property
    def at_waypoints(self) -> bool:
        """Whether measurements are taken at the waypoints only."""
        return self.every_m is None

    def split(self, polyline: Tensor, carried: float = 0.0) -> tuple[list[Tensor], Tensor, float]:
        """A path cut at its measurements: the legs that end at each, and what is left.

        Args:
            polyline: `k x d` Tensor, the path's vertices (k >= 1).
            carried: Distance travelled since the last measurement before the path.

        Returns:
            The legs, each a `j x d` polyline from the previous measurement (or the path's
            start) to the next measurement (its last vertex); the `i x d` rest of the path
            after the last measurement (the whole path if it holds none); and the distance
            carried after the path.
        """
        polyline = polyline.to(DTYPE)
        points, after = self.points(polyline, carried)
        legs: list[Tensor] = []
        rest = [polyline[0]]
        taken = 0
        for b in polyline[1:]:
            a = rest[-1]
            # The measurements on the segment a -> b, in order (points() gives them so).
            while taken < points.shape[0] and _on_segment(points[taken], a, b):
                stop = points[taken]
                legs.append(torch.stack([*rest, stop]))
                rest, a, taken = [stop], stop, taken + 1
            rest.append(b)
        if self.every_m is None:  # at the waypoint: the path's end is the measurement
            return [polyline], polyline[-1:], 0.0
        return legs, torch.stack(rest).to(DTYPE), after

    def points(self, polyline: Tensor, carried: float = 0.0) -> tuple[Tensor, float]:
        """The measurements along one leg and the distance carried to the next.

        Args:
            polyline: `k x d` Tensor, the leg's vertices from where it starts to its
                waypoint (k >= 1).
            carried: Distance travelled since the last measurement before the leg, >= 0
                (a measurement overdue, ``carried >= every_m``, is taken where the leg
                starts).

        Returns:
            The `m x d` Tensor of measurement positions along the leg, in order, and the
            distance travelled since the last of them when the leg ends. At
            waypoints only: the waypoint, and 0.
        """
        polyline = polyline.to(DTYPE)
        if self.every_m is None:
            return polyline[-1:], 0.0
        step = float(self.every_m)
        points: list[Tensor] = []
        since = float(carried)
        if not (math.isfinite(since) and since >= 0):
            raise ValueError(f"carried must be a finite distance >= 0, got {carried!r}")
        for a, b in zip(polyline[:-1], polyline[1:], strict=True):
            seg = float((b - a).norm())
            if seg == 0.0:
                continue
            # Positions along this segment, measured from a, where the spacing falls.
            # (Not before a: an overdue measurement is taken at the segment's start.)
            first = max(step - since, 0.0)
            # A tiny tolerance keeps a point that lands on the segment's end in floats.
            count = math.floor((seg - first) / step + 1e-9) + 1 if first <= seg + 1e-12 else 0
            if count > 0:
                at = first + step * torch.arange(count, dtype=DTYPE)
                at = at.clamp(max=seg)
                points.append(a + (at / seg).unsqueeze(-1) * (b - a))
                since = seg - float(at[-1])
            else:
                since += seg
        if not points:
            return polyline[:0].to(DTYPE), since
        return torch.cat(points).to(DTYPE), since


def _on_segment(p: Tensor, a: Tensor, b: Tensor) -> bool:
    """Whether `d` point ``p`` lies on the segment from ``a`` to ``b`` (within rounding)."""
    ab, ap = b - a, p - a
    length = float(ab.norm())
    if length == 0.0:
        return bool(ap.norm() <= 1e-9)
    along = float((ap * ab).sum()) / length
    off = float((ap - along / length * ab).norm())
    return -1e-9 <= along <= length + 1e-9 and off <= 1e-9 * max(1.0, length)
