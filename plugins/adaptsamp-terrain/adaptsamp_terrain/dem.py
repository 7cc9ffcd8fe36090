"""Terrain elevation from a real digital elevation map: the Jacksboro fault DEM matplotlib ships.

The map (``jacksboro_fault_dem.npz``, read with
``matplotlib.cbook.get_sample_data``) is a 344 x 403 grid of elevations in
metres, 3 arc-seconds apart (about 93 m north-south and 74 m east-west), of
the Jacksboro fault, Tennessee. Row 0 is its northern edge, column 0 its
western one. A window of it is stretched over the workspace with north up
(``+y``) and east right (``+x``) and interpolated bilinearly between its
cells (:mod:`adaptsamp_terrain.grid`).
"""

from __future__ import annotations

from functools import cache

import numpy as np
from matplotlib import cbook
from torch import Tensor

from adaptsamp.options import Count, NonNegativeCount, PositiveMagnitude
from adaptsamp_terrain.grid import GridField

DEM_FILE = "jacksboro_fault_dem.npz"


@cache
def elevation() -> np.ndarray:
    """The whole DEM, `344 x 403` elevations in metres (row 0 north), read-only."""
    path = cbook.get_sample_data(DEM_FILE, asfileobj=False)
    with np.load(path) as data:
        values = np.asarray(data["elevation"], dtype=np.float64)
    values.setflags(write=False)
    return values


class DEM(GridField):
    """Elevation of a window of the Jacksboro fault DEM; localising means finding its summit.

    The window's north-west cell is (``row``, ``col``) of the DEM and it is
    ``rows x cols`` cells; its cells become the grid points of the field,
    corners on the workspace's corners, so one metre of the workspace spans
    ``(cols - 1) / (x_hi - x_lo)`` cells east-west and
    ``(rows - 1) / (y_hi - y_lo)`` north-south. The default window (28 x 43
    cells, 3 cells per metre on the study's 9 m x 14 m) holds the DEM's
    highest point, 1076 m, near the middle of the workspace. ``sources`` is
    the highest point of the window.

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds.
        row: The window's northernmost row of the DEM (0 is the DEM's north edge).
        col: The window's westernmost column of the DEM.
        rows: Rows of the window (north-south), at least 2.
        cols: Columns of the window (east-west), at least 2.
        vertical_scale: Factor on the elevations (1: metres), in (0, 1e12]; the field's
            unit says what one unit of its values is (``100 m`` at 0.01).
        noise_variance: Variance of the measurement noise, in the scaled units
            squared, in (0, 1e12] (4: a 2 m standard deviation at scale 1).
    """

    unit = "m"  # at vertical_scale 1; a scaled window says its own unit

    def __init__(
        self,
        bounds: Tensor,
        row: NonNegativeCount = 276,
        col: NonNegativeCount = 205,
        rows: Count = 43,
        cols: Count = 28,
        vertical_scale: PositiveMagnitude = 1.0,
        noise_variance: PositiveMagnitude = 4.0,
    ) -> None:
        dem = elevation()
        sides = (("row", row, rows, dem.shape[0]), ("col", col, cols, dem.shape[1]))
        for name, start, size, total in sides:
            if size < 2:
                raise ValueError(f"{name}s must be at least 2, got {size}")
            if start < 0 or start + size > total:
                raise ValueError(
                    f"{name} {start} + {name}s {size} leaves the DEM, which has {total} {name}s"
                )
        window = dem[row : row + rows, col : col + cols] * float(vertical_scale)
        super().__init__(bounds, window, noise_variance, origin="upper")
        self.window = (row, col, rows, cols)
        scale = float(vertical_scale)
        self.unit = "m" if scale == 1 else f"{1 / scale:g} m"
        self.vertical_scale = float(vertical_scale)
