"""Binning many distinct positions into at most ``max_points`` for the exact GP.

The map's GP is exact on distinct positions (replicates collapse into
sufficient statistics), at a cost cubic in their number. Beyond a budget,
positions are snapped to the centroid of their cell in the finest square
lattice that leaves at most ``max_points`` cells occupied: every measurement
is still used, as a replicate at its cell's centroid. Snapping to the centroid
(not the cell centre) leaves the cell's mean measurement unbiased for the
field at that point to first order in the cell size; what remains is the
field's variation within a cell, which the GP then reads as extra noise, so
the posterior variance errs on the high side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

# Bisection steps on log(cell): the cell is then within 2^-30 of its bound's ratio.
_STEPS = 30


@dataclass(frozen=True)
class Binned:
    """Positions as the GP is fit on them.

    Args:
        points: `n x 2` array, each measurement's position (its cell's centroid
            when binned; the measured one otherwise).
        distinct: Distinct measured positions.
        locations: Distinct positions after binning (``<= max_points``).
        cell: Side of the lattice cell in metres, or None if nothing was binned.
    """

    points: Array
    distinct: int
    locations: int
    cell: float | None


def _cells(points: Array, lower: Array, cell: float) -> NDArray[np.int64]:
    """The index of each point's occupied cell (0 .. k - 1, in order of first key)."""
    keys = np.floor((points - lower) / cell).astype(np.int64)
    keys -= keys.min(axis=0)
    flat = keys[:, 0] * (int(keys[:, 1].max()) + 1) + keys[:, 1]
    _, inverse = np.unique(flat, return_inverse=True)
    return inverse.reshape(-1)


def bin_positions(points: Array, lower: Array, max_points: int) -> Binned:
    """Snap ``points`` to cell centroids if they hold more than ``max_points`` distinct ones.

    Args:
        points: `n x 2` array of measurement positions (finite).
        lower: `2` array, the lattice's origin (the workspace's lower corner).
        max_points: Most distinct positions the GP is fit on.

    Returns:
        The positions to fit on; unchanged if already few enough.
    """
    distinct = int(np.unique(points, axis=0).shape[0])
    if distinct <= max_points:
        return Binned(points, distinct, distinct, None)
    span = float((points.max(axis=0) - lower).max())
    # A cell of twice the span leaves one cell; the smallest gap between
    # distinct points leaves every point in its own (> max_points).
    coarse, fine = 2.0 * span, span / (4.0 * np.sqrt(distinct)) / 1e3
    for _ in range(_STEPS):
        middle = float(np.sqrt(coarse * fine))
        if int(_cells(points, lower, middle).max()) + 1 > max_points:
            fine = middle
        else:
            coarse = middle
    cells = _cells(points, lower, coarse)
    counts = np.bincount(cells).astype(np.float64)
    centroids = np.stack(
        [np.bincount(cells, weights=points[:, d]) / counts for d in range(points.shape[1])],
        axis=-1,
    )
    return Binned(centroids[cells], distinct, int(counts.shape[0]), coarse)
