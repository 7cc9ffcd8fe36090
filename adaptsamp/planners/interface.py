"""The planner: how far a robot looks ahead when it chooses where to go next.

A robot whose opening is over asks its planner for a path. The planner gets a
:class:`PlanRequest` -- the map and the robot as a variant sees them (the
:class:`~adaptsamp.acquisition.Decision`), the variant's information function
over paths, the graph the robot moves on, where it stands, the path length it
has left and where it must end -- and returns the waypoints of its plan: nodes of
the graph, travelled in turn along the graph's shortest routes, measured on as
:class:`~adaptsamp.graphs.Sensing` says. The robot follows the plan's first
waypoint (or its whole plan, ``replan: path``) and asks again (receding horizon).

Every plan is feasible: after its last waypoint the robot can still reach the
end node within the budget (:meth:`PlanRequest.feasible`). An empty plan says
that nothing is worth the budget: the robot goes to the end node (if any) and stops.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field

import torch
from torch import Tensor

from adaptsamp.acquisition import Decision
from adaptsamp.acquisition.path_information import PathInformation
from adaptsamp.graphs import MotionGraph, Sensing
from adaptsamp.registry import Registry

#: Slack (m) in every budget comparison: a plan that is shorter than the budget by less
#: than rounding is feasible.
BUDGET_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Teammate:
    """Another robot of the team, as a planner that plans for the team sees it.

    Args:
        start: The node it stands on (or will start its next plan from).
        budget: Path length (m) it has left (inf: no budget).
        end: The node it must end at, or None.
    """

    start: int
    budget: float = math.inf
    end: int | None = None


@dataclass(frozen=True)
class PlanRequest:
    """What a planner knows when its robot asks for a path.

    Args:
        decision: The map (``decision.model``), the map's candidates and the robot,
            as a one-step variant sees them.
        information: The variant's information function over paths.
        graph: The graph the robot moves on.
        start: The node the robot stands on.
        allowed: `n` bool Tensor over the graph's nodes: where the robot may plan
            waypoints (its region, minus the nodes other robots are heading to).
        budget: Path length (m) the robot has left (inf: no budget).
        end: The node every run of this robot must end at, or None.
        sensing: Where the robot measures along its path.
        carried: Distance (m) travelled since the robot's last measurement (for
            ``sensing.every_m``).
        pending: `p x d` Tensor, the points the other robots are yet to measure at
            by their current plans (a planner may treat them as measured).
        generator: The robot's planning random stream (seeded by the run).
        team: The team's other robots that have a plan, for a planner that shares the
            work out among them (``tour``): the engine fills it when the robots share
            the workspace (a scenario without a partition); empty: this robot plans
            alone.
    """

    decision: Decision
    information: PathInformation
    graph: MotionGraph
    start: int
    allowed: Tensor
    budget: float = math.inf
    end: int | None = None
    sensing: Sensing = Sensing()
    carried: float = 0.0
    pending: Tensor = field(default_factory=lambda: torch.zeros(0, 2, dtype=torch.float64))
    generator: torch.Generator = field(default_factory=torch.Generator)
    team: tuple[Teammate, ...] = ()

    def remaining_after(self, waypoints: Sequence[int]) -> float:
        """Budget (m) left after travelling ``waypoints`` from :attr:`start`."""
        return self.budget - self.graph.length([self.start, *waypoints])

    def feasible(self, waypoints: Sequence[int]) -> bool:
        """Whether the robot can travel ``waypoints`` and then still reach :attr:`end`
        within the budget."""
        last = waypoints[-1] if waypoints else self.start
        to_end = 0.0 if self.end is None else float(self.graph.distances(last)[self.end])
        return self.remaining_after(waypoints) - to_end >= -BUDGET_TOLERANCE

    def reachable(self, node: int) -> Tensor:
        """`n` bool Tensor: the allowed nodes the robot can go to from ``node`` and still
        reach the end within what is left of the budget after getting to ``node`` from
        :attr:`start` by the graph's shortest route."""
        spent = float(self.graph.distances(self.start)[node])
        out = self.graph.distances(node)
        to_end = 0.0 if self.end is None else self.graph.distances(self.end)
        return self.allowed & (spent + out + to_end <= self.budget + BUDGET_TOLERANCE)

    def measurements(self, waypoints: Sequence[int]) -> tuple[Tensor, float]:
        """The `m x 2` points the robot would measure at along ``waypoints`` (from
        :attr:`start`, the carried distance counted), and the distance carried after."""
        carried = self.carried
        points = []
        previous = self.start
        for node in waypoints:
            leg = self.graph.polyline([previous, int(node)])
            taken, carried = self.sensing.points(leg, carried)
            points.append(taken)
            previous = int(node)
        if not points:
            return self.graph.nodes[:0], carried
        return torch.cat(points), carried


class Planner(ABC):
    """How a robot chooses its path; one instance per robot per run (it may keep state).

    A new planner declares its options in ``__init__``'s signature (see
    :mod:`adaptsamp.options`) and implements :meth:`plan`.
    """

    @abstractmethod
    def plan(self, request: PlanRequest) -> list[int]:
        """The waypoints of the robot's plan: graph nodes after :attr:`PlanRequest.start`,
        every one allowed, the plan feasible (:meth:`PlanRequest.feasible`); empty when
        nothing is worth the budget.

        Raises:
            PlanningError: If the planner fails (a solver's error): the run fails
                with its message, the study goes on.
        """


class PlanningError(RuntimeError):
    """A planner could not plan (its solver failed): the run fails with this message."""


#: The planner kinds by name: ``planner: {name: lookahead, depth: 3}``.
PLANNERS: Registry[Planner] = Registry("planner", base=Planner)
#: The planner a scenario has unless it names one: today's one greedy step.
DEFAULT_PLANNER = "greedy"
