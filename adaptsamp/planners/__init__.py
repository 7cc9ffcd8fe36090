"""Planners: how far a robot looks ahead, as a component (``planner: {name: ...}``)."""

from adaptsamp.planners.cmaes import CMAESPlanner
from adaptsamp.planners.greedy import GreedyPlanner
from adaptsamp.planners.interface import (
    BUDGET_TOLERANCE,
    DEFAULT_PLANNER,
    PLANNERS,
    Planner,
    PlanningError,
    PlanRequest,
    Teammate,
)
from adaptsamp.planners.lookahead import LookaheadPlanner
from adaptsamp.planners.mcts import MCTSPlanner
from adaptsamp.planners.paths import PathBuilder, PlannedPath
from adaptsamp.planners.tour import TourPlanner, team_routes

__all__ = [
    "BUDGET_TOLERANCE",
    "CMAESPlanner",
    "DEFAULT_PLANNER",
    "PLANNERS",
    "GreedyPlanner",
    "LookaheadPlanner",
    "MCTSPlanner",
    "PlannedPath",
    "PathBuilder",
    "Planner",
    "PlanningError",
    "PlanRequest",
    "Teammate",
    "TourPlanner",
    "team_routes",
]
