"""Scenarios of the study: HT and RW (one UAV), FVP and DVP (three UGVs)."""

from adaptsamp.registry import Registry
from adaptsamp.scenarios.openings import MOVES, Opening, RandomWalk, Request, Sweep
from adaptsamp.scenarios.scenario import (
    Scenario,
    dynamic_voronoi,
    fixed_voronoi,
    random_walk_first,
    sweep_first,
)

SCENARIOS: Registry[Scenario] = Registry("scenario")
SCENARIOS.add("HT", sweep_first, description="UAV: sweep first, then adaptive")
SCENARIOS.add("RW", random_walk_first, description="UAV: random walk first, then adaptive")
SCENARIOS.add("FVP", fixed_voronoi, description="3 UGVs: fixed Voronoi partition")
SCENARIOS.add("DVP", dynamic_voronoi, description="3 UGVs: dynamic Voronoi partition")

__all__ = [
    "MOVES",
    "SCENARIOS",
    "Opening",
    "RandomWalk",
    "Request",
    "Scenario",
    "Sweep",
    "dynamic_voronoi",
    "fixed_voronoi",
    "random_walk_first",
    "sweep_first",
]
