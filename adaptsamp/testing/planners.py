"""Conformance mixin for planners: what the engine relies on of every plan.

A new planner's test is one line of setup::

    class TestMyPlanner(PlannerTestCase, unittest.TestCase):
        def create_planner(self):
            return MyPlanner(depth=2)

The plans are asked for on a small grid roadmap of the unit square with a GP
map of a few measurements (:func:`sample_request`): every waypoint must be an
allowed node, every plan feasible (the end reachable within the budget after
it), the same for generators of one seed, and empty when no node is reachable.
"""

from __future__ import annotations

import functools
import math
from abc import abstractmethod
from dataclasses import replace
from typing import Any

import torch
from torch import Tensor

from adaptsamp.acquisition import VARIANTS, Decision
from adaptsamp.graphs import EdgeGraph, MotionGraph, Sensing
from adaptsamp.models import GPMap, ModelSettings
from adaptsamp.planners import Planner, PlanRequest
from adaptsamp.registry import Component
from adaptsamp.workspace import DTYPE

#: Measurements every 0.2 m along the paths.
EVERY_20_CM = Sensing(every_m=0.2)
#: The unit square's bounds.
UNIT_SQUARE = torch.tensor([[0.0, 0.0], [1.0, 1.0]], dtype=DTYPE)
#: Measurements of a smooth field in the unit square.
SAMPLES = [((0.0, 0.0), 0.1), ((0.5, 0.6), 0.9), ((0.9, 0.2), 0.3)]


def grid_graph(side: int = 4) -> EdgeGraph:
    """A ``side x side`` grid of nodes over the unit square, each joined to its four
    neighbours; node 0 is (0, 0) and the last node (1, 1)."""
    axis = torch.linspace(0.0, 1.0, side, dtype=DTYPE)
    nodes = torch.stack(torch.meshgrid(axis, axis, indexing="ij"), -1).reshape(-1, 2)
    edges = []
    for i in range(side):
        for j in range(side):
            k = i * side + j
            if j + 1 < side:
                edges.append((k, k + 1))
            if i + 1 < side:
                edges.append((k, k + side))
    return EdgeGraph(nodes, torch.tensor(edges))


def unit_square_map(
    samples: list[tuple[tuple[float, float], float]] = SAMPLES, noise: float = 1e-10
) -> GPMap:
    """A Matern-3/2 map of the unit square at fixed hyperparameters (lengthscale 0.45,
    outputscale 1, ``noise``, zero prior mean) holding ``samples``."""
    axis = torch.linspace(0.0, 1.0, 12, dtype=DTYPE)
    candidates = torch.stack(torch.meshgrid(axis, axis, indexing="ij"), -1).reshape(-1, 2)
    fixed: Any = {"lengthscale": 0.45, "outputscale": 1.0, "noise": noise}
    m = GPMap(
        UNIT_SQUARE,
        candidates,
        ModelSettings(kernel=Component("matern32")),
        mean="zero",
        units="raw",
        hyperparameters=fixed,
    )
    for x, y in samples:
        m.add(torch.tensor(x, dtype=DTYPE), y)
    m.refit()
    return m


@functools.cache
def _sample_map() -> GPMap:
    """:func:`unit_square_map` of :data:`SAMPLES`, built once (requests only read it)."""
    return unit_square_map()


def sample_request(
    graph: MotionGraph | None = None,
    *,
    variant: str = "InterestTrace",
    budget: float = 2.0,
    start: int = 0,
    end: int | None = -1,
    allowed: Tensor | None = None,
    sensing: Sensing = EVERY_20_CM,
    seed: int = 0,
) -> PlanRequest:
    """A request on :func:`grid_graph` (or ``graph``) and :func:`unit_square_map`.

    Args:
        graph: The graph (default: the 4 x 4 grid).
        variant: The variant whose information the paths are scored by.
        budget: Path length (m) left.
        start: The robot's node.
        end: The end node (-1: the last node; None: no end).
        allowed: `n` bool Tensor of the nodes the robot may plan to (default: all).
        sensing: Where the robot measures.
        seed: The seed of the request's generator.
    """
    graph = grid_graph() if graph is None else graph
    n = graph.num_nodes
    m = _sample_map()
    decision = Decision(
        model=m.model(),
        candidates=m.candidates,
        allowed=torch.ones(len(m.candidates), dtype=torch.bool),
        position=graph.nodes[start],
        pending=m.candidates[:0],
    )
    built = VARIANTS.build(variant)
    return PlanRequest(
        decision=decision,
        information=built.path_information(decision),
        graph=graph,
        start=start,
        allowed=torch.ones(n, dtype=torch.bool) if allowed is None else allowed,
        budget=budget,
        end=None if end is None else end % n,
        sensing=sensing,
        generator=torch.Generator().manual_seed(seed),
    )


class PlannerTestCase:
    """Mix into ``unittest.TestCase``; implement :meth:`create_planner` (a fresh one per call)."""

    assertEqual: Any
    assertTrue: Any

    @abstractmethod
    def create_planner(self) -> Planner:
        """The planner under test, as a run would get it."""

    def _check_plan(self, request: PlanRequest, plan: list[int]) -> None:
        self.assertTrue(isinstance(plan, list), "a plan is a list of node indices")
        for node in plan:
            self.assertTrue(isinstance(node, int) and 0 <= node < request.graph.num_nodes)
            self.assertTrue(bool(request.allowed[node]), f"waypoint {node} is not allowed")
        self.assertTrue(request.feasible(plan), f"plan {plan} overruns the budget")

    def test_plan_uses_allowed_nodes_only(self) -> None:
        graph = grid_graph()
        allowed = torch.ones(graph.num_nodes, dtype=torch.bool)
        allowed[[5, 6, 9]] = False  # the middle of the grid
        request = sample_request(graph, allowed=allowed, budget=3.0)
        plan = self.create_planner().plan(request)
        self._check_plan(request, plan)
        self.assertTrue(len(plan) > 0, "a reachable allowed node was left unplanned")

    def test_plan_is_feasible(self) -> None:
        for budget in (2.0, 2.4, 4.0):
            request = sample_request(budget=budget)
            plan = self.create_planner().plan(request)
            self._check_plan(request, plan)

    def test_plan_is_feasible_without_an_end(self) -> None:
        request = sample_request(end=None, budget=1.0, sensing=Sensing())
        plan = self.create_planner().plan(request)
        self._check_plan(request, plan)
        self.assertTrue(len(plan) > 0)

    def test_plan_is_deterministic_for_a_seeded_generator(self) -> None:
        first = self.create_planner().plan(sample_request(budget=3.0, seed=7))
        second = self.create_planner().plan(sample_request(budget=3.0, seed=7))
        self.assertEqual(first, second)

    def test_plan_is_empty_when_nothing_is_reachable(self) -> None:
        # The end is 2 m away along the grid and the budget shorter: nowhere to go.
        request = sample_request(budget=1.0)
        self.assertEqual(self.create_planner().plan(request), [])
        nowhere = torch.zeros(request.graph.num_nodes, dtype=torch.bool)
        self.assertEqual(self.create_planner().plan(replace(request, allowed=nowhere)), [])

    def test_plan_on_an_endless_budget(self) -> None:
        request = sample_request(budget=math.inf, end=None)
        plan = self.create_planner().plan(request)
        self._check_plan(request, plan)
