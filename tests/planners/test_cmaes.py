import unittest

import pytest

from adaptsamp.planners import PLANNERS, CMAESPlanner
from adaptsamp.testing import PlannerTestCase
from adaptsamp.testing.planners import sample_request
from tests.planners.enumeration import best_staircase, corner_request, score_of


class TestCMAESConformance(PlannerTestCase, unittest.TestCase):
    def create_planner(self):
        return CMAESPlanner(waypoints=3, generations=6, population=8)


def test_cmaes_finds_the_best_staircase():
    request = corner_request()
    best, value = best_staircase(request)
    plan = CMAESPlanner(waypoints=4, generations=15, population=12).plan(request)
    assert score_of(request, plan) == pytest.approx(value, rel=1e-12)
    # The same staircase, maybe through fewer waypoints (the routes between them fill in).
    route = request.graph.polyline([request.start, *plan])
    assert route.tolist() == request.graph.polyline([request.start, *best]).tolist()


def test_the_repair_keeps_every_plan_within_the_budget():
    for budget in (2.2, 2.6, 3.5):
        request = sample_request(budget=budget, seed=3)
        plan = CMAESPlanner(waypoints=8, generations=4, population=8).plan(request)
        assert plan and request.feasible(plan)


def test_a_seed_fixes_the_plan():
    a = CMAESPlanner(generations=5).plan(sample_request(budget=3.0, seed=11))
    b = CMAESPlanner(generations=5).plan(sample_request(budget=3.0, seed=11))
    assert a == b


@pytest.mark.parametrize(
    "key, value",
    [("waypoints", 21), ("generations", 10**5), ("population", 1), ("step_size", 0.0)],
)
def test_unbounded_options_are_refused_at_their_key(key, value):
    with pytest.raises(Exception, match=key):
        PLANNERS.component({"name": "cmaes", key: value})
