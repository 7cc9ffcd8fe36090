"""The one-step greedy planner: the next waypoint alone, as the reference study chooses."""

from __future__ import annotations

import torch

from adaptsamp.planners.interface import PLANNERS, Planner, PlanRequest


class GreedyPlanner(Planner):
    """One waypoint: the reachable neighbour whose leg brings the most information.

    Each neighbour of the robot's node (every node, on the complete graph of
    straight legs) from which the end can still be reached is scored by the
    variant's information of the measurements its leg would take; a leg too short
    to hold one is scored by its waypoint, where the robot would be next. Ties go
    to the lowest node index. On the workspace's grid with measurements at the
    waypoints, this is the variant's own choice: a scenario without a planner runs
    exactly as the reference study.
    """

    def plan(self, request: PlanRequest) -> list[int]:
        """``[best neighbour]``, or ``[]`` if none is reachable within the budget."""
        options = request.graph.neighbors(request.start)
        options = options[request.reachable(request.start)[options]]
        if options.numel() == 0:
            return []
        scores = torch.empty(options.numel(), dtype=torch.float64)
        for i, node in enumerate(options.tolist()):
            points, _ = request.measurements([node])
            if points.shape[0] == 0:
                points = request.graph.nodes[node : node + 1]
            scores[i] = request.information(points.unsqueeze(0))[0]
        return [int(options[int(torch.argmax(scores))])]


PLANNERS.add("greedy", GreedyPlanner)
