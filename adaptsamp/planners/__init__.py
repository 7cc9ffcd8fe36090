"""Planners: how far a robot looks ahead, as a component (``planner: {name: ...}``)."""

from adaptsamp.planners.greedy import GreedyPlanner
from adaptsamp.planners.interface import (
    BUDGET_TOLERANCE,
    DEFAULT_PLANNER,
    PLANNERS,
    Planner,
    PlanningError,
    PlanRequest,
)

__all__ = [
    "BUDGET_TOLERANCE",
    "DEFAULT_PLANNER",
    "PLANNERS",
    "GreedyPlanner",
    "Planner",
    "PlanningError",
    "PlanRequest",
]
