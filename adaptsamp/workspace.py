"""The rectangular workspace and its discretised candidate set (docs/method.md §1)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import torch
from torch import Tensor

#: The dtype of every tensor of positions, values and maps, in every module.
DTYPE = torch.float64


@dataclass(frozen=True)
class Workspace:
    """An obstacle-free rectangle with a regular grid of candidate points.

    Candidates are ordered row by row (``y`` outer, ``x`` inner), so candidate
    ``i`` of the study's grid is ``(i % 10, i // 10)``; ties in an information
    function go to the lowest index.

    Args:
        x: ``(x_lo, x_hi)`` in metres.
        y: ``(y_lo, y_hi)`` in metres.
        spacing: Grid spacing of the candidates in metres.
    """

    x: tuple[float, float] = (0.0, 9.0)
    y: tuple[float, float] = (0.0, 14.0)
    spacing: float = 1.0

    @property
    def bounds(self) -> Tensor:
        """`2 x 2` Tensor ``[[x_lo, y_lo], [x_hi, y_hi]]`` (BoTorch convention)."""
        return torch.tensor([[self.x[0], self.y[0]], [self.x[1], self.y[1]]], dtype=DTYPE)

    @property
    def area(self) -> float:
        """Area of the rectangle in square metres."""
        return (self.x[1] - self.x[0]) * (self.y[1] - self.y[0])

    def candidates(self) -> Tensor:
        """`n x 2` Tensor of grid points, row-major (``y`` outer, ``x`` inner)."""
        xs = _axis(self.x, self.spacing)
        ys = _axis(self.y, self.spacing)
        gy, gx = torch.meshgrid(ys, xs, indexing="ij")
        return torch.stack([gx.reshape(-1), gy.reshape(-1)], dim=-1)

    def contains(self, points: Tensor, tol: float = 1e-9) -> Tensor:
        """`n` bool Tensor: whether each of the `n x 2` ``points`` lies in the rectangle."""
        if tol == 1e-9:
            lo, hi = self._box  # asked at every step of a run: built once
        else:
            b = self.bounds
            lo, hi = b[0] - tol, b[1] + tol
        return ((points >= lo) & (points <= hi)).all(dim=-1)

    @cached_property
    def _box(self) -> tuple[Tensor, Tensor]:
        """`2` lower and `2` upper corners widened by the default tolerance of :meth:`contains`."""
        b = self.bounds
        return b[0] - 1e-9, b[1] + 1e-9


def _axis(lims: tuple[float, float], spacing: float) -> Tensor:
    # Round the count so a float spacing such as 0.1 cannot drop the last point.
    count = int(round((lims[1] - lims[0]) / spacing)) + 1
    return lims[0] + spacing * torch.arange(count, dtype=DTYPE)
