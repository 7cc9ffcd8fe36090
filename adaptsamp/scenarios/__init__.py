"""Scenarios of the study: HT and RW (one UAV), FVP and DVP (three UGVs), and openings."""

from adaptsamp.registry import Registry
from adaptsamp.scenarios.openings import (
    MOVES,
    OPENINGS,
    Opening,
    RandomWalk,
    Request,
    Sweep,
    random_walk,
    sweep,
)
from adaptsamp.scenarios.planning import PathBudget, PathPlanning, Replan
from adaptsamp.scenarios.scenario import (
    Scenario,
    dynamic_voronoi,
    fixed_voronoi,
    random_walk_first,
    sweep_first,
)

#: Scenario presets: name -> a factory of the :class:`Scenario` (team, opening, partition).
SCENARIOS: Registry[Scenario] = Registry("scenario", base=Scenario)
SCENARIOS.add("HT", sweep_first)
SCENARIOS.add("RW", random_walk_first)
SCENARIOS.add("FVP", fixed_voronoi)
SCENARIOS.add("DVP", dynamic_voronoi)

__all__ = [
    "MOVES",
    "OPENINGS",
    "SCENARIOS",
    "Opening",
    "PathBudget",
    "PathPlanning",
    "Replan",
    "RandomWalk",
    "Request",
    "Scenario",
    "Sweep",
    "dynamic_voronoi",
    "fixed_voronoi",
    "random_walk",
    "random_walk_first",
    "sweep",
    "sweep_first",
]
