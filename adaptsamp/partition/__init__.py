"""Workspace partitions that assign each robot the region it may sample in."""

from adaptsamp.partition.partition import Generator, Generators, Partition, validate_bounds
from adaptsamp.partition.voronoi import (
    PARTITIONS,
    DynamicVoronoi,
    FixedVoronoi,
    nearest_site,
    power_cells,
    validate_sites,
    voronoi_cells,
)

__all__ = [
    "PARTITIONS",
    "DynamicVoronoi",
    "FixedVoronoi",
    "Generator",
    "Generators",
    "Partition",
    "nearest_site",
    "power_cells",
    "validate_bounds",
    "validate_sites",
    "voronoi_cells",
]
