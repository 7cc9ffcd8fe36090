"""Robots for adaptsamp: a lattice robot, a UAV that accelerates, its hover energy, and a
weighted Voronoi partition for a team of unequal robots.

Installed, they are components by name in a study config (entry points of the
groups ``adaptsamp.motion_models``, ``.cost_models`` and ``.partitions``)::

    scenarios:
      DVP:
        team: {motion: grid, speed: [0.5, 0.8, 1.2]}
        partition: {name: weighted_voronoi, by: speed}
      RW:
        team: {motion: trapezoidal, speed: 3.6, acceleration: 1.5, cost: hover_energy}
"""

from adaptsamp_robots.grid import GridLeg, GridMotion
from adaptsamp_robots.uav import HoverEnergy, TrapezoidalFlight
from adaptsamp_robots.weighted import (
    WeightedVoronoi,
    balanced_weights,
    robot_weights,
    weighted_voronoi,
)

__all__ = [
    "GridLeg",
    "GridMotion",
    "HoverEnergy",
    "TrapezoidalFlight",
    "WeightedVoronoi",
    "balanced_weights",
    "robot_weights",
    "weighted_voronoi",
]
