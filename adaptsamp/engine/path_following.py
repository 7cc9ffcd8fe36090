"""A robot following its planner's paths: the legs to its next measurements.

Once a robot's opening is over and its scenario plans (a planner other than the one
greedy step, a graph, sensing along the path or a path budget), the robot's
:class:`PathFollower` turns its planner's plans into legs. From the graph node the
robot is heading to it asks the planner for waypoints, travels the graph's shortest
routes to them, and is cut at each point where it measures
(:meth:`adaptsamp.graphs.Sensing.split`): each cut is one leg of the run, ending in
a measurement. After the last measurement of a plan the robot has the rest of the
route to its waypoint still to go; it plans again as it sets out on it, since
nothing is measured on the way (receding horizon). When the planner has nothing
left worth the budget the robot goes to the end point, measuring on the way as it
would on any path, and stops there.
"""

from __future__ import annotations

import bisect
import time as clock
from collections import deque
from collections.abc import Callable

import torch
from torch import Tensor

from adaptsamp.graphs import MotionGraph
from adaptsamp.planners import BUDGET_TOLERANCE, Planner, PlanningError, PlanRequest, Teammate
from adaptsamp.scenarios import PathPlanning
from adaptsamp.workspace import DTYPE

#: Makes the robot's :class:`~adaptsamp.planners.PlanRequest` for a plan from ``node``
#: with ``budget`` metres left and ``carried`` metres since its last measurement.
RequestMaker = Callable[[int, float, float], PlanRequest]


class PathFollower:
    """The planned legs of one robot.

    Args:
        planner: The robot's planner (its own instance).
        graph: The graph the robot moves on.
        planning: The scenario's planning (sensing, budget, replanning).
        end: The node the robot must end at, or None.
    """

    def __init__(
        self, planner: Planner, graph: MotionGraph, planning: PathPlanning, end: int | None
    ) -> None:
        self.planner = planner
        self.graph = graph
        self.planning = planning
        self.end = end
        #: The polylines still to travel, each ending where the robot measures.
        self.legs: deque[Tensor] = deque()
        #: The node the planned path ends at, and the `k x 2` polyline to it from the
        #: robot's last measurement (None before the first plan).
        self.node: int | None = None
        self.rest: Tensor | None = None
        #: Path length (m) the robot had travelled when it began to plan.
        self.spent_before = 0.0
        #: Seconds spent in the planner, and the number of plans it made.
        self.planning_s = 0.0
        self.plans = 0

    def pending(self) -> Tensor:
        """`p x 2` Tensor: where the robot is yet to measure by its current plan."""
        if not self.legs:
            return torch.zeros(0, 2, dtype=DTYPE)
        return torch.stack([leg[-1] for leg in self.legs])

    def teammate(self, travelled: float) -> Teammate | None:
        """The robot as another robot's planner sees it: the node its plan ends at and the
        budget it has left from there; None before its first plan.

        Args:
            travelled: Path length (m) the robot has travelled in the run.
        """
        if self.node is None or self.rest is None:
            return None
        budget = self.planning.budget
        limit = float("inf") if budget is None else budget.distance_m
        ahead = _length(self.rest) + sum(_length(leg) for leg in self.legs)
        left = limit - (travelled - self.spent_before) - ahead
        return Teammate(start=self.node, budget=max(left, 0.0), end=self.end)

    def next_leg(self, position: Tensor, travelled: float, request: RequestMaker) -> Tensor | None:
        """The `k x 2` polyline from ``position`` to the robot's next measurement, or None
        when it is done: then :attr:`rest` is the route it still travels to its last node.

        Args:
            position: `2` Tensor, where the robot is (its last measurement).
            travelled: Path length (m) the robot has travelled in the run.
            request: Makes the planner's request.

        Raises:
            PlanningError: If the planner fails or returns a plan that is not allowed or
                not feasible.
        """
        if self.legs:
            return self.legs.popleft()
        if self.node is None:
            self.spent_before = travelled
            self.node = self.graph.nearest(position)
            self.rest = _joined(position.unsqueeze(0).to(DTYPE), self.graph.nodes[self.node])
        assert self.rest is not None
        budget = self.planning.budget
        limit = float("inf") if budget is None else budget.distance_m
        # Each plan moves the robot on by at least one edge, within a finite budget; the
        # cap stops a planner that wanders without measuring on an unbounded one.
        for _ in range(4 * self.graph.num_nodes + 8):
            rest_length = _length(self.rest)
            left = limit - (travelled - self.spent_before) - rest_length
            ask = request(self.node, left, rest_length)
            started = clock.perf_counter()
            plan = [int(n) for n in self.planner.plan(ask)]
            self.planning_s += clock.perf_counter() - started
            self.plans += 1
            self._check(ask, plan)
            homeward = not plan
            if homeward:
                if self.end is None or self.node == self.end:
                    return None
                plan = [self.end]
            waypoints = self._travelled(plan)
            legs = self._cut(waypoints)
            self.node = waypoints[-1]
            if legs:
                self.legs.extend(legs)
                return self.legs.popleft()
            if homeward:
                return None
        raise PlanningError(
            f"the planner made {self.plans} plans without the robot measuring once: it "
            "moves too little per plan for the sensing spacing"
        )

    def _travelled(self, plan: list[int]) -> list[int]:
        """The waypoints of ``plan`` the robot travels before it plans again."""
        replan = self.planning.replan
        if replan == "path":
            return plan
        if replan == "measurement" and not self.planning.sensing.at_waypoints:
            return plan[: self._first_measuring_prefix(plan)]
        return plan[:1]

    def _first_measuring_prefix(self, plan: list[int]) -> int:
        """The fewest waypoints of ``plan`` whose route holds a measurement (all of them if
        none does short of the last).

        A longer prefix's route extends a shorter one's, and the measurements along a path
        do not move when it is extended, so whether a prefix measures is monotone in its
        length: a doubling search, then bisection, finds it in O(log k) splits of routes
        up to twice its length, where trying each prefix in turn took k."""
        assert self.node is not None and self.rest is not None
        node, rest, sensing = self.node, self.rest, self.planning.sensing

        def measures(k: int) -> bool:
            route = self.graph.polyline([node, *plan[:k]])
            legs, _, _ = sensing.split(torch.cat([rest, route[1:]]))
            return bool(legs)

        last = len(plan) - 1  # the prefixes tried: 1 .. len(plan) - 1; else the whole plan
        low, high = 0, 1  # no prefix up to low measures
        while high <= last:
            if measures(high):  # the first of low + 1 .. high - 1 that measures, else high
                return low + 1 + bisect.bisect_left(range(low + 1, high), True, key=measures)
            low, high = high, 2 * high
        # The first of low + 1 .. last that measures, else last + 1 (the whole plan).
        return low + 1 + bisect.bisect_left(range(low + 1, last + 1), True, key=measures)

    def _cut(self, waypoints: list[int]) -> list[Tensor]:
        """The legs to the measurements along the route through ``waypoints``; sets
        :attr:`rest` to what is left after the last of them."""
        assert self.node is not None and self.rest is not None
        sensing = self.planning.sensing
        if sensing.at_waypoints:
            legs, previous, rest = [], self.node, self.rest
            for node in waypoints:
                route = self.graph.polyline([previous, node])
                legs.append(torch.cat([rest, route[1:]]))
                rest, previous = route[-1:], node
            self.rest = rest
            return legs
        route = self.graph.polyline([self.node, *waypoints])
        legs, self.rest, _ = sensing.split(torch.cat([self.rest, route[1:]]))
        return legs

    def _check(self, request: PlanRequest, plan: list[int]) -> None:
        name = type(self.planner).__name__
        if not plan:
            return
        n = self.graph.num_nodes
        bad = [w for w in plan if not 0 <= w < n]
        if bad:
            raise PlanningError(
                f"{name} planned node {bad[0]}, not a node of the graph (0 to {n - 1})"
            )
        if plan[0] == request.start:
            raise PlanningError(f"{name} planned the node the robot stands on ({plan[0]})")
        outside = [w for w in plan if not bool(request.allowed[w]) and w != self.end]
        if outside:
            raise PlanningError(f"{name} planned node {outside[0]}, outside the robot's region")
        if not request.feasible(plan):
            over = -request.remaining_after(plan)
            raise PlanningError(
                f"{name} planned a path that cannot reach the end within the budget "
                f"({request.budget:.6g} m left; over by {over + BUDGET_TOLERANCE:.3g} m or more)"
            )


def _joined(start: Tensor, node: Tensor) -> Tensor:
    """`k x 2`: the straight way from `1 x 2` ``start`` to `2` ``node`` (one vertex if
    the robot stands on it)."""
    if torch.equal(start[0], node):
        return start
    return torch.cat([start, node.unsqueeze(0)])


def _length(polyline: Tensor) -> float:
    """Length (m) of a `k x 2` polyline."""
    if polyline.shape[0] < 2:
        return 0.0
    return float((polyline[1:] - polyline[:-1]).norm(dim=-1).sum())
