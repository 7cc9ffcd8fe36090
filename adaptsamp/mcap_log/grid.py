"""The candidates as a regular grid: where each candidate's value goes in a grid message."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class Lattice:
    """A rectangular lattice holding every candidate at one cell.

    Args:
        origin: ``(x, y)`` of the lowest-left cell's centre (m).
        cell: ``(dx, dy)`` cell sizes (m).
        columns: Cells along x.
        rows: Cells along y.
        cells: `c` flat indices (row-major from the lowest row) of the candidates.
    """

    origin: tuple[float, float]
    cell: tuple[float, float]
    columns: int
    rows: int
    cells: NDArray[np.int64]

    @classmethod
    def of(cls, candidates: NDArray[np.float64], tol: float = 1e-6) -> Lattice:
        """The smallest lattice of the spacing the candidates show that holds them all.

        Args:
            candidates: `c x 2` positions (m), on a regular grid (a workspace's
                candidates, possibly with cells left out).
            tol: How far off the lattice, in cells, a candidate may lie.

        Raises:
            ValueError: If the candidates are not on a regular grid.
        """
        points = np.asarray(candidates, dtype=np.float64).reshape(-1, 2)
        low = points.min(axis=0)
        steps = []
        for axis in (0, 1):
            gaps = np.diff(np.unique(points[:, axis]))
            gaps = gaps[gaps > tol * max(1.0, float(np.abs(points[:, axis]).max()))]
            steps.append(float(gaps.min()) if len(gaps) else 1.0)
        step = np.asarray(steps)
        index = (points - low) / step
        whole = np.rint(index)
        if not np.all(np.abs(index - whole) <= tol * max(1.0, float(whole.max()))):
            raise ValueError("the candidates are not on a regular grid")
        ij = whole.astype(np.int64)
        columns, rows = (int(v) + 1 for v in ij.max(axis=0))
        return cls(
            (float(low[0]), float(low[1])),
            (steps[0], steps[1]),
            columns,
            rows,
            ij[:, 1] * columns + ij[:, 0],
        )

    def cell_data(self, *layers: NDArray[np.floating]) -> bytes:
        """Interleaved float32 cells of ``layers`` (each `c` values), NaN where no candidate is.

        Returns:
            ``rows * columns * len(layers) * 4`` bytes, little-endian, row-major.
        """
        grid = np.full((self.rows * self.columns, len(layers)), np.nan, dtype="<f4")
        for k, layer in enumerate(layers):
            grid[self.cells, k] = np.asarray(layer, dtype=np.float32)
        return grid.tobytes()

    def values(self, data: bytes, layers: int) -> NDArray[np.float32]:
        """The inverse of :meth:`cell_data`: `layers x c` float32 values at the candidates."""
        grid = np.frombuffer(data, dtype="<f4").reshape(self.rows * self.columns, layers)
        return grid[self.cells].T.copy()
