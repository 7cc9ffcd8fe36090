import unittest
from dataclasses import replace

import pytest
import torch

from adaptsamp.acquisition import VARIANTS
from adaptsamp.graphs import Sensing, StraightGraph
from adaptsamp.planners import PLANNERS, LookaheadPlanner, PathBuilder
from adaptsamp.testing import PlannerTestCase
from adaptsamp.testing.planners import grid_graph, sample_request
from tests.planners.enumeration import best_score, enumerate_paths, score_of


class TestLookaheadConformance(PlannerTestCase, unittest.TestCase):
    def create_planner(self):
        return LookaheadPlanner(depth=3, beam=8)


@pytest.mark.parametrize("depth", [1, 2, 4])
def test_full_width_lookahead_finds_the_enumerated_optimum(depth):
    request = sample_request(budget=3.0)
    plan = LookaheadPlanner(depth=depth, beam=10_000).plan(request)
    assert len(plan) <= depth
    assert score_of(request, plan) == pytest.approx(best_score(request, depth), rel=1e-12)


def test_homeward_scoring_finds_the_enumerated_optimum_of_whole_trajectories():
    request = sample_request(budget=3.0)
    plan = LookaheadPlanner(depth=3, beam=10_000, homeward=True).plan(request)
    best = best_score(request, 3, homeward=True)
    assert score_of(request, plan, homeward=True) == pytest.approx(best, rel=1e-12)
    # The way home is measured too: worth more than the path alone.
    assert best > score_of(request, plan)


def test_a_narrow_beam_is_no_better_than_the_optimum():
    request = sample_request(budget=3.0)
    narrow = score_of(request, LookaheadPlanner(depth=4, beam=1).plan(request))
    assert narrow <= best_score(request, 4) + 1e-12


def test_the_enumeration_counts_every_feasible_path():
    # From the corner of the 4 x 4 grid with no budget limit: 2, then 2 * 3 paths.
    request = sample_request(budget=100.0)
    assert len(enumerate_paths(request, 1)) == 2
    assert len(enumerate_paths(request, 2)) == 2 + 2 * 3


def test_depth_one_at_the_waypoints_on_the_complete_graph_is_the_variants_choice():
    request = sample_request(budget=10.0, sensing=Sensing(), end=None)
    graph = StraightGraph(request.decision.candidates)
    decision = replace(request.decision, position=graph.nodes[0])
    variant = VARIANTS.build("InterestTrace")
    information = variant.path_information(decision)
    allowed = torch.ones(graph.num_nodes, dtype=torch.bool)
    req = replace(
        request, graph=graph, decision=decision, information=information, start=0, allowed=allowed
    )
    plan = LookaheadPlanner(depth=1).plan(req)
    assert plan == [VARIANTS.build("InterestTrace").choose(decision)]
    assert plan == PLANNERS.build("greedy").plan(req)


def test_an_unbounded_depth_is_refused_at_its_key():
    with pytest.raises(Exception, match="depth"):
        PLANNERS.component({"name": "lookahead", "depth": 25})
    with pytest.raises(Exception, match="beam"):
        PLANNERS.component({"name": "lookahead", "beam": 10**6})


def test_the_plan_on_a_larger_grid_is_feasible_and_deep():
    request = sample_request(grid_graph(6), budget=4.0)
    plan = LookaheadPlanner(depth=4, beam=16).plan(request)
    assert len(plan) == 4 and request.feasible(plan)


def test_a_zero_horizon_is_the_greedy_step():
    request = sample_request(budget=3.0)
    assert LookaheadPlanner(horizon_m=0.0).plan(request) == PLANNERS.build("greedy").plan(request)


@pytest.mark.parametrize("horizon", [0.6, 1.2])
def test_a_full_width_horizon_search_finds_the_best_path_that_reaches_the_horizon(horizon):
    request = sample_request(budget=3.0)
    plan = LookaheadPlanner(depth=6, beam=10_000, horizon_m=horizon).plan(request)
    builder = PathBuilder(request)
    path = builder.through(plan)
    # The plan reaches the horizon (on this grid every path can go further within 3 m).
    assert path.length >= horizon - 1e-12
    # ... and is the best of the paths that first reach it (their last edge crosses it).
    finished = [
        p
        for p in enumerate_paths(request, 6)
        if p.length >= horizon and builder.through(p.waypoints[:-1]).length < horizon
    ]
    best = float(builder.score(finished).max())
    assert score_of(request, plan) == pytest.approx(best, rel=1e-12)
