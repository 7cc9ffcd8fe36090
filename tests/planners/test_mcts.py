import unittest

import pytest

from adaptsamp.planners import PLANNERS, MCTSPlanner
from adaptsamp.testing import PlannerTestCase
from adaptsamp.testing.planners import sample_request
from tests.planners.enumeration import best_staircase, corner_request, score_of


class TestMCTSConformance(PlannerTestCase, unittest.TestCase):
    def create_planner(self):
        return MCTSPlanner(iterations=48, rollout_depth=3, batch=8)


def test_mcts_finds_the_best_staircase():
    request = corner_request()
    best, value = best_staircase(request)
    plan = MCTSPlanner(iterations=64, rollout_depth=4, batch=8).plan(request)
    assert plan == best
    assert score_of(request, plan) == pytest.approx(value, rel=1e-12)


def test_other_seeds_give_feasible_plans_and_one_seed_one_plan():
    plans = {}
    for seed in range(3):
        request = sample_request(budget=3.0, seed=seed)
        plan = MCTSPlanner(iterations=32, batch=4).plan(request)
        assert request.feasible(plan) and plan
        plans[seed] = plan
    assert MCTSPlanner(iterations=32, batch=4).plan(sample_request(budget=3.0, seed=1)) == plans[1]


def test_one_iteration_at_a_time_is_a_plan_too():
    request = sample_request(budget=3.0)
    plan = MCTSPlanner(iterations=8, batch=1, rollout_depth=0).plan(request)
    assert len(plan) >= 1 and request.feasible(plan)


@pytest.mark.parametrize(
    "key, value",
    [("iterations", 10**6), ("rollout_depth", 51), ("exploration", -1.0), ("batch", 0)],
)
def test_unbounded_options_are_refused_at_their_key(key, value):
    with pytest.raises(Exception, match=key):
        PLANNERS.component({"name": "mcts", key: value})
