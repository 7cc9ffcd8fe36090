"""The graphs robots move on, the obstacles they go around, and where they measure."""

from adaptsamp.graphs.graph import EdgeGraph, MotionGraph, StraightGraph
from adaptsamp.graphs.kinds import DEFAULT_GRAPH, GRAPHS, check_reaches
from adaptsamp.graphs.obstacles import FreeSpace, obstacle_polygons
from adaptsamp.graphs.sensing import Sensing

__all__ = [
    "DEFAULT_GRAPH",
    "GRAPHS",
    "EdgeGraph",
    "FreeSpace",
    "MotionGraph",
    "Sensing",
    "StraightGraph",
    "check_reaches",
    "obstacle_polygons",
]
