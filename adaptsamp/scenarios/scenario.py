"""Scenarios: a team, its partition of the workspace, and the opening each robot starts with."""

from __future__ import annotations

from dataclasses import dataclass

from adaptsamp.registry import Component
from adaptsamp.robots import UAV, UGVS, Team
from adaptsamp.scenarios.planning import PathPlanning


@dataclass(frozen=True)
class Scenario:
    """How a run is set up, apart from its field, map and variant.

    A config changes any part (``scenarios: {FVP: {team: {battery_s: 300},
    opening: {samples: 3}, partition: {name: voronoi, fixed: true}}}``).

    Args:
        name: The study's name for it (HT, RW, FVP, DVP).
        team: The robots.
        opening: What each robot does first (``adaptsamp.scenarios.OPENINGS``).
        partition: How the workspace is split among the robots
            (``adaptsamp.partition.PARTITIONS``), or None: each robot may go anywhere.
        planning: How the robots plan once the opening is over (the reference study's
            one greedy step unless set).
    """

    name: str
    team: Team
    opening: Component
    partition: Component | None = None
    planning: PathPlanning = PathPlanning()


def sweep_first() -> Scenario:
    """HT: the UAV sweeps a 6 x 6 boustrophedon, then samples adaptively; the baseline
    is the sweep alone."""
    return Scenario("HT", (UAV,), Component("sweep"))


def random_walk_first() -> Scenario:
    """RW: the UAV takes 15 random-walk samples, then samples adaptively; the baseline
    walks on."""
    return Scenario("RW", (UAV,), Component("random_walk"))


def fixed_voronoi() -> Scenario:
    """FVP: three UGVs, each in its cell of the initial positions' Voronoi partition:
    5 random-walk samples, then adaptive."""
    return Scenario(
        "FVP",
        tuple(UGVS),
        Component("random_walk", {"samples": 5}),
        Component("voronoi", {"fixed": True}),
    )


def dynamic_voronoi() -> Scenario:
    """DVP: as FVP, with the cells recomputed from the robots' positions at every request."""
    return Scenario(
        "DVP", tuple(UGVS), Component("random_walk", {"samples": 5}), Component("voronoi")
    )
