"""A field given by a grid of values spread over the workspace, bilinear between its points.

This is the one mapping from a grid to the workspace that every field of
this package uses:

- A grid of ``rows x cols`` values (``rows, cols >= 2``) is stretched over the
  workspace rectangle, its corner values on the rectangle's corners. Column
  ``j`` lies at ``x_j = x_lo + j (x_hi - x_lo) / (cols - 1)``. With
  ``origin="lower"`` row ``i`` lies at ``y_i = y_lo + i (y_hi - y_lo) / (rows - 1)``
  (row 0 along the bottom edge, as ``values[i, j]`` of the candidates' own
  row-major order); with ``origin="upper"`` at ``y_hi - i (y_hi - y_lo) / (rows - 1)``
  (row 0 along the top edge, as in an image or a map with north up).
- Between grid points the field is linear in each axis: scipy's
  ``RegularGridInterpolator(..., method="linear")``. In the cell with corners
  ``f00 = f(x_j, y_i)``, ``f10 = f(x_{j+1}, y_i)``, ``f01 = f(x_j, y_{i+1})``,
  ``f11 = f(x_{j+1}, y_{i+1})`` and local coordinates ``u, v`` in ``[0, 1]``,
  ``f = (1-u)(1-v) f00 + u(1-v) f10 + (1-u) v f01 + u v f11``.
- A point outside the rectangle takes the value of the nearest point on its
  edge.

Bilinear interpolation takes its maximum over a cell at a corner, so the
field's highest point is its highest grid point.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import torch
from scipy.interpolate import RegularGridInterpolator
from torch import Tensor

from adaptsamp.fields import Field, source_points

#: Where a grid's row 0 lies: the bottom edge (``y_lo``) or the top edge (``y_hi``).
Origin = Literal["lower", "upper"]


class GridField(Field):
    """Values on a regular grid over the workspace, bilinear in between (see the module).

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds.
        values: `rows x cols` array of finite values, ``rows, cols >= 2``.
        noise_variance: Variance of the Gaussian measurement noise.
        origin: Where row 0 of ``values`` lies: ``"lower"`` (``y_lo``) or
            ``"upper"`` (``y_hi``).
        sources: The points to localise, each in the workspace; by default
            the highest grid point (the lowest row, then column, of the
            bottom-up grid on ties).
    """

    grid: Tensor
    points: Tensor

    def __init__(
        self,
        bounds: Tensor,
        values: np.ndarray,
        noise_variance: float,
        origin: Origin = "lower",
        sources: Sequence[Sequence[float]] | None = None,
    ) -> None:
        super().__init__(bounds, noise_variance)
        grid = np.asarray(values, dtype=np.float64)
        if grid.ndim != 2 or min(grid.shape) < 2:
            raise ValueError(f"a grid needs at least 2 x 2 values, got shape {grid.shape}")
        if not np.isfinite(grid).all():
            raise ValueError("every value of a grid must be finite")
        if origin not in ("lower", "upper"):
            raise ValueError(f"origin must be 'lower' or 'upper', got {origin!r}")
        # Stored bottom-up: row i at y_i ascending, whatever the origin.
        grid = np.ascontiguousarray(grid[::-1] if origin == "upper" else grid)
        lo, hi = self.bounds.numpy()
        rows, cols = grid.shape
        self.x_axis = np.linspace(lo[0], hi[0], cols)
        self.y_axis = np.linspace(lo[1], hi[1], rows)
        self._interpolate = RegularGridInterpolator(
            (self.y_axis, self.x_axis), grid, method="linear"
        )
        self.register_buffer("grid", torch.from_numpy(grid))
        self.register_buffer("points", self._sources(sources))

    def _sources(self, sources: Sequence[Sequence[float]] | None) -> Tensor:
        if sources is None:
            i, j = np.unravel_index(int(np.argmax(self.grid.numpy())), self.grid.shape)
            return torch.tensor([[self.x_axis[j], self.y_axis[i]]], dtype=torch.float64)
        return source_points(sources, self.bounds)

    def evaluate_true(self, X: Tensor) -> Tensor:
        """Noise-free values at `batch_shape x 2` locations -> `batch_shape`."""
        lo, hi = self.bounds
        inside = torch.maximum(torch.minimum(X.detach().to(torch.float64), hi), lo)
        yx = inside.reshape(-1, 2).flip(-1).numpy()
        return torch.from_numpy(self._interpolate(yx)).reshape(X.shape[:-1])

    @property
    def sources(self) -> Tensor:  # type: ignore[override]
        """`k x 2` Tensor of the points to localise (the highest point by default)."""
        return self.points
