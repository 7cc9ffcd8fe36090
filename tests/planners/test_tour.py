import itertools
import unittest
from dataclasses import replace

import numpy as np
import pytest
import torch

from adaptsamp.planners import PLANNERS, PlanningError, Teammate, TourPlanner, team_routes
from adaptsamp.testing import PlannerTestCase
from adaptsamp.testing.planners import grid_graph, sample_request
from tests.planners.enumeration import best_staircase, corner_request, score_of


class TestTourConformance(PlannerTestCase, unittest.TestCase):
    def create_planner(self):
        return TourPlanner(nodes=6, solutions=50)


def line_problem():
    """Five places on a line at 0, 1, 2, 3, 4 (m); the start is place 0, the end place 4."""
    x = np.arange(5.0)
    return np.abs(x[:, None] - x[None, :])


def brute_force_prize(distances, start, end, prizes, budget):
    """The most prize any route from start to end within the budget collects."""
    inner = [p for p in range(len(distances)) if p not in (start, end)]
    best = 0.0
    for k in range(len(inner) + 1):
        for subset in itertools.permutations(inner, k):
            route = [start, *subset, end]
            length = sum(distances[a, b] for a, b in itertools.pairwise(route))
            if length <= budget + 1e-9:
                best = max(best, sum(prizes[p] for p in subset))
    return best


def test_one_route_collects_the_enumerated_best_prize():
    # A star: the start and end at the centre, four places around at different distances.
    points = np.array([[0, 0], [0, 0], [1, 0], [0, 2], [-3, 0], [0, -1]], dtype=float)
    D = np.linalg.norm(points[:, None] - points[None, :], axis=-1)
    prizes = np.array([0, 0, 1.0, 3.0, 5.0, 0.5])
    for budget in (2.0, 4.5, 6.0, 8.0, 13.0):
        (route,) = team_routes(D, [0], [1], prizes, [budget])
        length = sum(D[a, b] for a, b in itertools.pairwise([0, *route, 1]))
        assert length <= budget + 1e-6
        collected = sum(prizes[p] for p in route)
        assert collected == pytest.approx(brute_force_prize(D, 0, 1, prizes, budget))


@pytest.mark.parametrize("robots", [2, 3])
def test_a_team_shares_the_places_out_within_each_budget(robots):
    gen = np.random.default_rng(robots)
    places = gen.uniform(0, 1, (12, 2))
    starts = list(range(robots))
    ends = list(range(robots, 2 * robots))
    places[:robots] = [[0, 0], [1, 0], [0, 1]][:robots]
    places[robots : 2 * robots] = places[:robots]  # each returns to its start
    D = np.linalg.norm(places[:, None] - places[None, :], axis=-1)
    prizes = np.zeros(12)
    prizes[2 * robots :] = gen.uniform(0.5, 1.0, 12 - 2 * robots)
    budgets = [1.5] * robots
    routes = team_routes(D, starts, ends, prizes, budgets)
    assert len(routes) == robots
    visited = [p for r in routes for p in r]
    assert len(visited) == len(set(visited)), "a place is visited by one robot only"
    assert set(visited) <= set(range(2 * robots, 12))
    for r, route in enumerate(routes):
        full = [starts[r], *route, ends[r]]
        assert sum(D[a, b] for a, b in itertools.pairwise(full)) <= budgets[r] + 1e-6
    # More robots collect at least what one robot alone would.
    (alone,) = team_routes(D, [0], [robots], prizes, [1.5])
    assert sum(prizes[visited]) >= sum(prizes[alone]) - 1e-9


def test_an_unsolvable_problem_is_a_planning_error():
    D = line_problem()
    # The end is 4 m from the start and the budget 1 m: no route at all.
    with pytest.raises(PlanningError, match="routing solver found no route"):
        team_routes(D, [0], [4], np.ones(5), [1.0])


def test_the_tour_collects_the_best_staircase_on_the_corner_grid():
    request = corner_request()
    _, value = best_staircase(request)
    plan = TourPlanner(nodes=4).plan(request)
    assert request.feasible(plan)
    # The route through its picked nodes is a staircase, so at most the best one.
    assert 0 < score_of(request, plan) <= value + 1e-12


def test_the_tour_with_a_team_shares_the_nodes_out():
    graph = grid_graph(5)
    team = (Teammate(start=4, budget=3.0, end=24), Teammate(start=20, budget=3.0, end=24))
    request = replace(sample_request(graph, budget=3.0), team=team)
    routes = TourPlanner(nodes=4).team_plan(request)
    assert len(routes) == 3
    assert request.feasible(routes[0]) and routes[0] == TourPlanner(nodes=4).plan(request)
    visited = [node for route in routes for node in route]
    assert len(visited) == len(set(visited)) > 4, "the nodes are shared out, once each"
    for mate, route in zip(team, routes[1:], strict=True):
        mates = replace(request, start=mate.start, budget=mate.budget, end=mate.end)
        assert mates.feasible(route)


def test_unbounded_options_are_refused_at_their_key():
    with pytest.raises(Exception, match="nodes"):
        PLANNERS.component({"name": "tour", "nodes": 201})
    with pytest.raises(Exception, match="solutions"):
        PLANNERS.component({"name": "tour", "solutions": 0})


def test_no_budget_takes_every_picked_node():
    request = sample_request(budget=float("inf"), end=None)
    plan = TourPlanner(nodes=5).plan(request)
    assert len(plan) == 5
    assert torch.tensor(plan).unique().numel() == 5
