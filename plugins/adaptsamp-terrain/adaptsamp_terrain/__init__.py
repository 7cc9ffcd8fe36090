"""Terrain fields for adaptsamp: a real digital elevation map (``dem``) and any grid (``gridded``).

Installed, they are fields by name in a study config (entry points of the
group ``adaptsamp.fields``)::

    field: {name: dem, row: 276, col: 205, rows: 43, cols: 28, noise_variance: 4}
    field: {name: gridded, path: my_survey.csv}
"""

from adaptsamp_terrain.dem import DEM, elevation
from adaptsamp_terrain.grid import GridField
from adaptsamp_terrain.gridded import Gridded, GridFileError, read_grid

__all__ = ["DEM", "GridField", "GridFileError", "Gridded", "elevation", "read_grid"]
