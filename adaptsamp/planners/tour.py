"""The tour planner: informative nodes ordered into a budget-feasible route by OR-Tools.

The planner picks the ``nodes`` most informative nodes one after another (each
by what it adds to those picked before it, so they spread over the map) and
hands them to OR-Tools' routing solver as a prize-collecting problem: a route
from the robot's node to its end node whose length is at most the budget left,
each node a disjunction whose penalty for leaving it out is proportional to its
information. :func:`team_routes` solves the same problem for a team (one route
per robot from its own start, a vehicle routing problem), and the planner uses
it when its request carries the other robots (:attr:`PlanRequest.team`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated

import numpy as np
import torch
from pydantic import Field, Strict
from torch import Tensor

from adaptsamp.planners.interface import PLANNERS, Planner, PlanningError, PlanRequest
from adaptsamp.planners.paths import PathBuilder

#: The most nodes a tour picks.
MAX_NODES = 200
#: The most solutions the routing search improves through.
MAX_SOLUTIONS = 100_000
#: The longest a routing search may take (s): a guard; the solution limit ends it first.
TIME_LIMIT_S = 30
#: The search branches a routing problem may explore per place (a deterministic bound).
BRANCHES_PER_PLACE = 2_000
#: Route lengths are integers for the solver: the budget becomes this many units.
LENGTH_UNITS = 1_000_000
#: The penalty (in length units) of leaving out the most informative node: far above
#: any route's length, so the solver collects information first and shortens second.
MAX_PENALTY = 1_000 * LENGTH_UNITS
#: Nodes whose gain a tour's lazy pick re-scores at once.
LAZY_BATCH = 16
TourNodes = Annotated[int, Strict(), Field(ge=1, le=MAX_NODES)]
Solutions = Annotated[int, Strict(), Field(ge=1, le=MAX_SOLUTIONS)]


def team_routes(
    distances: np.ndarray,
    starts: Sequence[int],
    ends: Sequence[int],
    prizes: np.ndarray,
    capacities: Sequence[float],
    solutions: int = 200,
) -> list[list[int]]:
    """Prize-collecting routes for a team: one per robot, within its budget.

    Args:
        distances: `n x n` array of route lengths between the problem's places.
        starts: Each robot's start place (an index into ``distances``).
        ends: Each robot's end place.
        prizes: `n` array, each place's value of a visit (0 for starts and ends; a
            place with a positive prize may be left out at a penalty proportional to
            it, and is visited at most once by the whole team).
        capacities: Each robot's budget, in the units of ``distances``.
        solutions: How many improving solutions the search goes through (it is
            deterministic for a given limit).

    Returns:
        Each robot's places in order, its start and end left out.

    Raises:
        PlanningError: If the solver finds no solution.
    """
    # OR-Tools loads at the first route: a run without a tour does not pay its import
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    n = len(distances)
    robots = len(starts)
    finite = distances[np.isfinite(distances)]
    top = max([float(finite.max()) if finite.size else 1.0, *[c for c in capacities]])
    unit = LENGTH_UNITS / max(top, 1e-12)
    dist = np.where(np.isfinite(distances), distances * unit, 10 * LENGTH_UNITS)
    dist = np.ceil(dist).astype(np.int64)  # up: a route within capacity is within budget
    manager = pywrapcp.RoutingIndexManager(n, robots, list(starts), list(ends))
    routing = pywrapcp.RoutingModel(manager)

    transit = routing.RegisterTransitMatrix(dist.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(transit)
    limits = [max(0, int(np.floor(c * unit))) for c in capacities]
    routing.AddDimensionWithVehicleCapacity(transit, 0, limits, True, "length")
    fixed = set(starts) | set(ends)
    best = float(prizes.max()) if prizes.size and float(prizes.max()) > 0 else 1.0
    for place in range(n):
        if place in fixed:
            continue
        penalty = 1 + int(MAX_PENALTY * max(0.0, float(prizes[place])) / best)
        routing.AddDisjunction([manager.NodeToIndex(place)], penalty)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    )
    params.solution_limit = int(solutions)
    params.time_limit.seconds = TIME_LIMIT_S
    # A small problem has fewer improving solutions than the limit: the search's branches
    # end it then, deterministically, long before the time guard.
    routing.AddSearchMonitor(routing.solver().BranchesLimit(BRANCHES_PER_PLACE * n))
    solution = routing.SolveWithParameters(params)
    if solution is None:
        raise PlanningError(
            f"the routing solver found no route for {robots} robot(s) over {n} places "
            f"(status {routing.status()})"
        )
    routes = []
    for robot in range(robots):
        index = routing.Start(robot)
        route = []
        index = solution.Value(routing.NextVar(index))
        while not routing.IsEnd(index):
            route.append(manager.IndexToNode(index))
            index = solution.Value(routing.NextVar(index))
        routes.append(route)
    return routes


class TourPlanner(Planner):
    """A route through the most informative nodes, ordered by OR-Tools within the budget.

    Up to ``nodes`` allowed nodes reachable within the budget are picked one by
    one, each the node whose position adds the most information to those
    picked before it; each is a prize worth that gain. OR-Tools' routing solver
    orders them into a route from the robot's node to its end node no longer
    than the budget left, leaving out the nodes that do not fit at a penalty
    proportional to their prize (guided local search, stopped after
    ``solutions`` improving solutions, so the plan is deterministic). With the
    other robots in the request (:attr:`PlanRequest.team`), the nodes are
    shared out among the team by one vehicle routing problem and the plan is
    this robot's route (``nodes`` are picked per robot). The plan is the route's
    nodes; the robot follows the first and plans again.

    Args:
        nodes: How many informative nodes to pick, in [1, 200].
        solutions: Improving solutions the routing search goes through, in
            [1, 100000].
    """

    def __init__(self, nodes: TourNodes = 16, solutions: Solutions = 50) -> None:
        self.nodes, self.solutions = nodes, solutions

    def plan(self, request: PlanRequest) -> list[int]:
        """The route's nodes after the start, or ``[]`` if no node is reachable."""
        return self.team_plan(request)[0]

    def team_plan(self, request: PlanRequest) -> list[list[int]]:
        """Every robot's route: this robot's first, then :attr:`PlanRequest.team`'s in turn
        (each ``[]`` if no node is reachable for this robot)."""
        reachable = request.reachable(request.start)
        reachable[request.start] = False
        if request.end is not None:
            reachable[request.end] = False
        options = reachable.nonzero().squeeze(-1)
        team = request.team
        if options.numel() == 0:
            return [[] for _ in range(1 + len(team))]
        # A team shares the nodes out: as many per robot as one robot would pick.
        picked, gains = self._pick(request, options, self.nodes * (1 + len(team)))
        graph = request.graph
        starts = [request.start, *[t.start for t in team]]
        ends = [request.end, *[t.end for t in team]]
        budgets = [request.budget, *[t.budget for t in team]]
        # The problem's places: every robot's start, every end, then the picked nodes.
        open_end = [e is None for e in ends]
        places = [*starts, *[e if e is not None else -1 for e in ends], *picked]
        count = len(places)
        D = np.zeros((count, count))
        for i, a in enumerate(places):
            if a < 0:
                continue
            row = graph.distances(a).numpy()
            for j, b in enumerate(places):
                D[i, j] = 0.0 if b < 0 else row[b]
        robots = len(starts)
        for r in range(robots):  # an open end: reached from anywhere at no cost
            if open_end[r]:
                D[:, robots + r] = 0.0
        # No budget: room for every place.
        unbounded = float(D[np.isfinite(D)].sum()) + 1.0
        finite_budget = [b if np.isfinite(b) else unbounded for b in budgets]
        prizes = np.zeros(count)
        prizes[2 * robots :] = gains
        routes = team_routes(
            D,
            list(range(robots)),
            list(range(robots, 2 * robots)),
            prizes,
            finite_budget,
            self.solutions,
        )
        plans = [[places[i] for i in route] for route in routes]
        return [self._feasible(request, plans[0]), *plans[1:]]

    def _pick(
        self, request: PlanRequest, options: Tensor, count: int
    ) -> tuple[list[int], list[float]]:
        """Up to ``count`` nodes, each adding the most information to those before it.

        Lazily (the greedy of submodular maximisation): a node's gain only shrinks as
        others are picked, so each round re-scores the nodes of the best last-known
        gains, :data:`LAZY_BATCH` at a time, until the best fresh gain beats every
        stale one.
        """
        positions = request.graph.nodes[options]
        with torch.no_grad():
            bound = request.information(positions.unsqueeze(1)).to(torch.float64).clone()
        chosen: list[int] = []
        gains: list[float] = []
        value = 0.0
        for _ in range(min(count, options.numel())):
            fresh = torch.full_like(bound, -torch.inf)
            order = torch.argsort(bound, descending=True, stable=True)
            order = order[torch.isfinite(bound[order])]
            if order.numel() == 0:
                break
            base = positions[torch.tensor(chosen, dtype=torch.long)]
            for first in range(0, order.numel(), LAZY_BATCH):
                batch_index = order[first : first + LAZY_BATCH]
                if chosen:
                    batch = torch.cat(
                        [
                            base.unsqueeze(0).expand(batch_index.numel(), -1, -1),
                            positions[batch_index].unsqueeze(1),
                        ],
                        dim=1,
                    )
                    with torch.no_grad():
                        scores = request.information(batch).to(torch.float64)
                    fresh[batch_index] = scores - value
                else:
                    fresh[batch_index] = bound[batch_index]
                rest = order[first + LAZY_BATCH :]
                if rest.numel() == 0 or float(fresh.max()) >= float(bound[rest[0]]):
                    break
            best = int(torch.argmax(fresh))  # the first of equal maxima
            gain = float(fresh[best])
            if chosen and gain <= 0:
                break
            bound = torch.where(torch.isfinite(fresh), fresh, bound)
            bound[best] = -torch.inf
            chosen.append(best)
            gains.append(max(gain, 0.0))
            value += gain
        return [int(options[i]) for i in chosen], gains

    def _feasible(self, request: PlanRequest, plan: list[int]) -> list[int]:
        """``plan`` cut after its last waypoint from which the end is still reachable
        (the solver's integer lengths round)."""
        builder = PathBuilder(request)
        path = builder.root()
        kept: list[int] = []
        for node in plan:
            longer = builder.extend(path, node)
            if not builder.fits(longer):
                break
            path = longer
            kept.append(node)
        return kept


PLANNERS.add("tour", TourPlanner)
