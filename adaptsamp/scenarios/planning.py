"""How a scenario's robots plan: their planner, the graph they move on, where they
measure along their paths and the path budget they plan against.

A scenario without any of these (:attr:`PathPlanning.reference`) runs as the reference
study does: each robot takes the variant's one greedy step over the workspace's grid,
in a straight line, and measures at its waypoint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from adaptsamp.graphs import Sensing
from adaptsamp.registry import Component

#: When a robot asks its planner again: at each waypoint of its plan, at the first
#: waypoint from which it has measured, or once the whole planned path is travelled.
Replan = Literal["waypoint", "measurement", "path"]
#: The planner every scenario has unless it names one.
GREEDY = Component("greedy")


@dataclass(frozen=True)
class PathBudget:
    """The path length a robot may travel, and where it must end (``budget:``).

    Args:
        distance_m: Path length (m) each robot may travel after its opening.
        end: ``(x, y)`` every robot must end at, or None: wherever its budget runs out.
    """

    distance_m: float
    end: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.distance_m) and self.distance_m > 0):
            raise ValueError(f"distance_m must be a finite number > 0, got {self.distance_m!r}")


@dataclass(frozen=True)
class PathPlanning:
    """A scenario's planning: planner, graph, sensing, budget and replanning.

    Args:
        planner: The planner (:data:`adaptsamp.planners.PLANNERS`), ``greedy`` unless set.
        graph: The graph the robots move on (:data:`adaptsamp.graphs.GRAPHS`), or None:
            the workspace's candidates joined by straight legs.
        sensing: Where the robots measure along their paths.
        budget: The path budget each robot plans against, or None (its cost model's
            budget alone).
        replan: ``waypoint``: ask the planner again at each waypoint (receding
            horizon); ``measurement``: at the first waypoint of the plan reached
            after a measurement (the plan's waypoints up to it are travelled);
            ``path``: travel the whole planned path first.
    """

    planner: Component = GREEDY
    graph: Component | None = None
    sensing: Sensing = Sensing()
    budget: PathBudget | None = None
    replan: Replan = "waypoint"

    @property
    def reference(self) -> bool:
        """Whether this is the reference study's planning: one greedy step over the grid,
        measured at the waypoints, no path budget."""
        return (
            self.planner.name == GREEDY.name
            and not self.planner.options
            and self.graph is None
            and self.sensing.at_waypoints
            and self.budget is None
            and self.replan == "waypoint"
        )
