"""The Monte-Carlo tree search planner: UCT over graph paths within the budget."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Annotated

import torch
from pydantic import Field, Strict

from adaptsamp.options import NonNegativeWeight
from adaptsamp.planners.interface import PLANNERS, Planner, PlanRequest
from adaptsamp.planners.paths import PathBuilder, PlannedPath

#: The most iterations (simulated paths) of one search.
MAX_ITERATIONS = 20_000
#: The most waypoints a rollout adds after the tree's leaf.
MAX_ROLLOUT_DEPTH = 50
#: The most leaves selected before their paths are scored together.
MAX_BATCH = 1024
Iterations = Annotated[int, Strict(), Field(ge=1, le=MAX_ITERATIONS)]
RolloutDepth = Annotated[int, Strict(), Field(ge=0, le=MAX_ROLLOUT_DEPTH)]
Batch = Annotated[int, Strict(), Field(ge=1, le=MAX_BATCH)]
Exploration = Annotated[NonNegativeWeight, Field(le=100.0)]


@dataclass
class _Node:
    """A node of the search tree: a path prefix and its statistics."""

    path: PlannedPath
    untried: list[int]
    children: dict[int, _Node] = field(default_factory=dict)
    visits: int = 0
    total: float = 0.0


class MCTSPlanner(Planner):
    """Monte-Carlo tree search (UCT) over the graph's paths within the budget.

    The tree's nodes are paths from the robot's node; an edge is one more
    waypoint, an allowed neighbour from which the end stays reachable. Each
    iteration descends the tree by the UCT rule (mean value, normalised by the
    best value seen, plus ``exploration * sqrt(ln N / n)``), adds one untried
    waypoint, and completes the path by a rollout of up to ``rollout_depth``
    random feasible waypoints (the cheap policy: each drawn with a probability
    proportional to what one measurement at it would bring on the current map,
    avoiding the nodes the path has visited where it can). The completed path is scored by the
    information of its measurements, and its value is backed up the tree.
    ``batch`` iterations are selected before their paths are scored together (a
    selected leaf counts as visited meanwhile, so the batch spreads). The plan is
    the best completed path found. Every random draw comes from the request's
    generator.

    Args:
        iterations: Completed paths per plan, in [1, 20000].
        rollout_depth: Random waypoints a rollout adds after the tree, in [0, 50].
        exploration: UCT's exploration constant, in [0, 100].
        batch: Iterations scored together, in [1, 1024].
    """

    def __init__(
        self,
        iterations: Iterations = 128,
        rollout_depth: RolloutDepth = 4,
        exploration: Exploration = 1.0,
        batch: Batch = 32,
    ) -> None:
        self.iterations, self.rollout_depth = iterations, rollout_depth
        self.exploration, self.batch = exploration, batch
        self._weights = torch.zeros(0, dtype=torch.float64)

    def plan(self, request: PlanRequest) -> list[int]:
        """The best completed path's waypoints, or ``[]`` if no neighbour is reachable."""
        builder = PathBuilder(request)
        gen = request.generator
        root = self._node(builder, builder.root(), gen)
        if not root.untried:
            return []
        # The rollout policy's weights: what one measurement at each node would bring.
        with torch.no_grad():
            value = request.information(request.graph.nodes.unsqueeze(1)).to(torch.float64)
        self._weights = value.clamp_min(0.0) + 1e-12 * float(value.abs().max().clamp_min(1.0))
        best: PlannedPath | None = None
        best_score = -math.inf
        scale = 0.0
        done = 0
        while done < self.iterations:
            leaves: list[list[_Node]] = []
            completed: list[PlannedPath] = []
            for _ in range(min(self.batch, self.iterations - done)):
                trail = self._select(builder, root, scale, gen)
                for node in trail:  # counted as visited until the batch is scored
                    node.visits += 1
                leaves.append(trail)
                completed.append(self._rollout(builder, trail[-1].path, gen))
            done += len(leaves)
            scores = builder.score(completed)
            for trail, path, score in zip(leaves, completed, scores.tolist(), strict=True):
                for node in trail:
                    node.total += score
                if score > best_score and path.waypoints:
                    best, best_score = path, score
            scale = max(scale, float(scores.abs().max()))
        return [] if best is None else list(best.waypoints)

    def _node(self, builder: PathBuilder, path: PlannedPath, gen: torch.Generator) -> _Node:
        options = builder.next_nodes(path)
        order = torch.randperm(options.numel(), generator=gen)
        return _Node(path, options[order].tolist())

    def _select(
        self, builder: PathBuilder, root: _Node, scale: float, gen: torch.Generator
    ) -> list[_Node]:
        """The trail from the root to a new leaf (or to a node with no way on)."""
        trail = [root]
        node = root
        while True:
            if node.untried:
                waypoint = node.untried.pop()
                child = self._node(builder, builder.extend(node.path, waypoint), gen)
                node.children[waypoint] = child
                trail.append(child)
                return trail
            if not node.children:
                return trail
            node = max(node.children.values(), key=lambda c: self._uct(node, c, scale))
            trail.append(node)

    def _uct(self, parent: _Node, child: _Node, scale: float) -> float:
        if child.visits == 0:
            return math.inf
        mean = child.total / child.visits / scale if scale > 0 else 0.0
        return mean + self.exploration * math.sqrt(math.log(parent.visits) / child.visits)

    def _rollout(
        self, builder: PathBuilder, path: PlannedPath, gen: torch.Generator
    ) -> PlannedPath:
        """``path`` with up to :attr:`rollout_depth` random feasible waypoints more."""
        for _ in range(self.rollout_depth):
            options = builder.next_nodes(path)
            if options.numel() == 0:
                break
            seen = torch.tensor([builder.request.start, *path.waypoints])
            fresh = options[~torch.isin(options, seen)]
            pool = fresh if fresh.numel() else options
            pick = int(torch.multinomial(self._weights[pool], 1, generator=gen))
            path = builder.extend(path, int(pool[pick]))
        return path


PLANNERS.add("mcts", MCTSPlanner)
