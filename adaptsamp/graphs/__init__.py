"""The graphs robots move on, and where they measure along their paths."""

from adaptsamp.graphs.graph import EdgeGraph, MotionGraph, StraightGraph
from adaptsamp.graphs.sensing import Sensing

__all__ = ["EdgeGraph", "MotionGraph", "Sensing", "StraightGraph"]
