"""Real terrain: a window of an elevation grid that matplotlib ships, bilinear over the workspace.

Two real grids come with matplotlib's sample data (read with
``matplotlib.cbook.get_sample_data``):

- ``jacksboro``: ``jacksboro_fault_dem.npz``, array ``elevation``, 344 x 403
  elevations in metres (int16), 3 arc-seconds apart, of the Jacksboro fault,
  Tennessee: ridges beside flat valley floors. Row 0 is its northern edge.
- ``topobathy``: ``topobathy.npz``, array ``topo``, 91 x 120 heights in metres
  of land and sea floor (float32, -1437 m to 2205 m) off the coast of British
  Columbia; its rows run south to north (``latitude`` ascending), so it is
  read flipped, row 0 north, as the other.

A window (``row``, ``col``: its north-west cell, counted from the grid's north
and west edges; ``rows x cols`` cells) is stretched over the workspace
rectangle, its corner cells on the rectangle's corners: column ``j`` lies at
``x_j = x_lo + j (x_hi - x_lo) / (cols - 1)`` and, with ``origin: upper`` (north
up), row ``i`` at ``y_hi - i (y_hi - y_lo) / (rows - 1)`` (``origin: lower``:
at ``y_lo + i ...``, north down). Between cells the field is bilinear: in the
cell with corners ``f00 = f(x_j, y_k)``, ``f10 = f(x_{j+1}, y_k)``, ``f01 = f(x_j,
y_{k+1})``, ``f11 = f(x_{j+1}, y_{k+1})`` and local coordinates ``u, v`` in
``[0, 1]``, ``f = (1-u)(1-v) f00 + u(1-v) f10 + (1-u) v f01 + u v f11``. A point
outside the rectangle takes the value of the nearest point on its edge.
"""

from __future__ import annotations

from functools import cache
from typing import Literal

import numpy as np
import torch
from torch import Tensor

from adaptsamp.fields.field import Field
from adaptsamp.options import Count, NonNegativeCount, NonNegativeMagnitude, PositiveMagnitude

#: Each dataset: its sample-data file, the array of heights in it, and whether its row 0 is south.
DATASETS: dict[str, tuple[str, str, bool]] = {
    "jacksboro": ("jacksboro_fault_dem.npz", "elevation", False),
    "topobathy": ("topobathy.npz", "topo", True),
}
Dataset = Literal["jacksboro", "topobathy"]
#: Where the window's northern row lies: along ``y_hi`` (``upper``, north up) or ``y_lo``.
Origin = Literal["upper", "lower"]


@cache
def heights(dataset: str) -> np.ndarray:
    """The whole grid of ``dataset``, `rows x cols` heights in metres, row 0 north, read-only.

    Raises:
        ValueError: For a dataset that is not one of :data:`DATASETS`.
    """
    if dataset not in DATASETS:
        raise ValueError(f"dataset must be one of {sorted(DATASETS)}, got {dataset!r}")
    from matplotlib import cbook  # matplotlib loads only when a terrain is built

    name, key, south_first = DATASETS[dataset]
    with np.load(cbook.get_sample_data(name, asfileobj=False)) as data:
        values = np.asarray(data[key], dtype=np.float64)
    values = np.ascontiguousarray(values[::-1] if south_first else values)
    values.setflags(write=False)
    return values


class Terrain(Field):
    """Heights of a window of a real elevation grid (module docstring: the mapping).

    ``sources`` is the window's highest cell (the first in row-major order on
    ties), where bilinear interpolation takes its maximum: localising means
    finding the summit.

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds.
        dataset: The grid: ``jacksboro`` (344 x 403 cells) or ``topobathy`` (91 x 120).
        row: The window's northernmost row, counted from the grid's north edge (0).
        col: The window's westernmost column, counted from the grid's west edge (0).
        rows: Rows of the window (north-south), at least 2; unset, to the grid's south edge.
        cols: Columns of the window (east-west), at least 2; unset, to the grid's east edge.
        origin: Where the window's northern row lies: ``upper`` (along the workspace's
            top edge, north up) or ``lower`` (along its bottom edge).
        vertical_scale: Factor on the heights (1: metres), in (0, 1e12]; the unit says
            what one unit of the values is (``100 m`` at 0.01).
        noise_variance: Variance of the measurement noise, in the scaled units squared,
            in [0, 1e12] (0: noise-free measurements).
    """

    grid: Tensor

    def __init__(
        self,
        bounds: Tensor,
        dataset: Dataset = "jacksboro",
        row: NonNegativeCount = 0,
        col: NonNegativeCount = 0,
        rows: Count | None = None,
        cols: Count | None = None,
        origin: Origin = "upper",
        vertical_scale: PositiveMagnitude = 1.0,
        noise_variance: NonNegativeMagnitude = 0.0,
    ) -> None:
        super().__init__(bounds, noise_variance)
        if self.dim != 2:
            raise ValueError(f"a terrain needs a 2-d workspace, got {self.dim}-d bounds")
        if origin not in ("upper", "lower"):
            raise ValueError(f"origin must be 'upper' or 'lower', got {origin!r}")
        whole = heights(dataset)
        rows = whole.shape[0] - row if rows is None else rows
        cols = whole.shape[1] - col if cols is None else cols
        for name, start, size, total in (
            ("row", row, rows, whole.shape[0]),
            ("col", col, cols, whole.shape[1]),
        ):
            if size < 2:
                raise ValueError(
                    f"{name}s: the window needs at least 2 {name}s, got {size} "
                    f"({name} {start} of the {dataset} grid's {total})"
                )
            if start + size > total:
                raise ValueError(
                    f"{name} {start} + {name}s {size} leaves the {dataset} grid, which has "
                    f"{total} {name}s (0 to {total - 1})"
                )
        window = whole[row : row + rows, col : col + cols] * float(vertical_scale)
        if not np.isfinite(window).all():
            i, j = (int(k) for k in np.argwhere(~np.isfinite(window))[0])
            raise ValueError(
                f"vertical_scale: {vertical_scale} makes the height of cell ({row + i}, "
                f"{col + j}) {window[i, j]}; every value must be finite"
            )
        # Stored bottom-up: grid[k] is the row along y_lo + k * (y_hi - y_lo) / (rows - 1).
        bottom_up = window[::-1] if origin == "upper" else window
        self.register_buffer("grid", torch.from_numpy(np.ascontiguousarray(bottom_up)))
        self.dataset = dataset
        self.window = (row, col, rows, cols)
        self.origin = origin
        self.vertical_scale = float(vertical_scale)
        self.unit = "m" if self.vertical_scale == 1 else f"{1 / self.vertical_scale:g} m"

    def node(self, i: int, j: int) -> Tensor:
        """The `2` workspace point of the window's cell ``(i, j)`` (row ``i`` from the north)."""
        rows, cols = self.grid.shape
        lo, hi = self.bounds
        k = rows - 1 - i if self.origin == "upper" else i
        fraction = torch.tensor([j / (cols - 1), k / (rows - 1)], dtype=torch.float64)
        return lo + fraction * (hi - lo)

    def evaluate_true(self, X: Tensor) -> Tensor:
        """Noise-free heights at `batch_shape x 2` locations -> `batch_shape`."""
        rows, cols = self.grid.shape
        lo, hi = self.bounds
        scaled = (X.detach().to(torch.float64) - lo) / (hi - lo)
        u = scaled[..., 0].clamp(0, 1) * (cols - 1)
        v = scaled[..., 1].clamp(0, 1) * (rows - 1)
        j = u.floor().clamp(max=cols - 2).long()
        k = v.floor().clamp(max=rows - 2).long()
        s, t = u - j, v - k
        g = self.grid
        return (
            (1 - s) * (1 - t) * g[k, j]
            + s * (1 - t) * g[k, j + 1]
            + (1 - s) * t * g[k + 1, j]
            + s * t * g[k + 1, j + 1]
        )

    @property
    def sources(self) -> Tensor:  # type: ignore[override]
        """`1 x 2` Tensor: the window's highest cell."""
        window = self.grid.flip(0) if self.origin == "upper" else self.grid  # row 0 north
        i, j = divmod(int(torch.argmax(window)), window.shape[1])
        return self.node(i, j).unsqueeze(0)
