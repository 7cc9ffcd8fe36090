from dataclasses import replace

import pytest
import torch

from adaptsamp.acquisition import VARIANTS, SequentialInformation
from adaptsamp.acquisition.standard import condition_on_pending
from adaptsamp.graphs import Sensing, StraightGraph
from adaptsamp.planners import PLANNERS, PlanRequest
from adaptsamp.testing.decisions import sample_decision
from adaptsamp.workspace import DTYPE

#: Variants whose information is the sequential one, each on a batch of paths.
SEQUENTIAL = ["MaxVar", "MaxMean", "Alpha0.5", "UCB", "PosteriorStdDev", "IntegratedVariance"]


def paths(b=3, m=3, seed=0):
    gen = torch.Generator().manual_seed(seed)
    return torch.rand(b, m, 2, generator=gen, dtype=DTYPE) * torch.tensor([10.0, 15.0])


@pytest.mark.parametrize("name", SEQUENTIAL)
def test_one_point_is_the_acquisitions_value(name):
    decision = sample_decision()
    X = paths(m=1)
    info = VARIANTS.build(name).path_information(decision)
    assert isinstance(info, SequentialInformation)
    with torch.no_grad():
        expected = VARIANTS.build(name).acquisition(decision)(X)
    assert torch.allclose(info(X), expected.reshape(-1), rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("name", ["MaxVar", "UCB", "PosteriorStdDev"])
def test_each_point_is_scored_on_the_map_conditioned_on_the_ones_before(name):
    decision = sample_decision()
    X = paths(b=2, m=3)
    batched = VARIANTS.build(name).path_information(decision)(X)
    for path, value in zip(X, batched.tolist(), strict=True):
        total = 0.0
        model = decision.model
        for j in range(len(path)):
            acqf = VARIANTS.build(name).acquisition(replace(decision, model=model))
            with torch.no_grad():
                total += float(acqf(path[j : j + 1].unsqueeze(0)))
                seen = path[j : j + 1]
                model = model.condition_on_observations(seen, model.posterior(seen).mean)
        assert value == pytest.approx(total, rel=1e-8, abs=1e-8)


def test_the_maxvar_path_is_the_variance_its_points_leave_in_turn():
    decision = sample_decision()
    X = paths(b=1, m=2)
    value = float(VARIANTS.build("MaxVar").path_information(decision)(X))
    model = decision.model
    first = float(model.posterior(X[:, :1]).variance)
    after = model.condition_on_observations(X[0, :1], model.posterior(X[0, :1]).mean)
    second = float(after.posterior(X[:, 1:]).variance)
    assert value == pytest.approx(first + second, rel=1e-8)
    assert second < float(model.posterior(X[:, 1:]).variance)


def test_pending_points_are_measured_in_the_fantasies():
    pending = torch.tensor([[9.0, 14.0], [2.0, 3.0]], dtype=DTYPE)
    decision = sample_decision(pending=pending)
    X = paths(b=2, m=2)
    value = VARIANTS.build("PosteriorStdDev").path_information(decision)(X)
    believed = condition_on_pending(decision.model, pending)
    for path, v in zip(X, value.tolist(), strict=True):
        first = float(believed.posterior(path[:1].unsqueeze(0)).variance.sqrt())
        after = believed.condition_on_observations(path[:1], believed.posterior(path[:1]).mean)
        second = float(after.posterior(path[1:].unsqueeze(0)).variance.sqrt())
        assert v == pytest.approx(first + second, rel=1e-8)


def test_fantasies_leave_the_variants_run_state_alone():
    variant = VARIANTS.build({"name": "MaxVarMaxMean", "threshold": 1e6})
    decision = sample_decision()
    info = variant.path_information(decision)
    assert variant.switched  # a mean variance far below the threshold: switched once
    variant.switched = False
    info(paths(m=3))
    assert not variant.switched, "the fantasised maps must not switch the real variant"


@pytest.mark.parametrize("name", ["MaxVar", "UCB", "InterestTrace"])
def test_greedy_at_the_waypoints_on_the_complete_graph_is_the_variants_choice(name):
    decision = sample_decision()
    graph = StraightGraph(decision.candidates)
    start = graph.nearest(decision.position)
    decision = replace(decision, position=graph.nodes[start])
    request = PlanRequest(
        decision=decision,
        information=VARIANTS.build(name).path_information(decision),
        graph=graph,
        start=start,
        allowed=torch.ones(graph.num_nodes, dtype=torch.bool),
        sensing=Sensing(),
    )
    variant = VARIANTS.build({"name": name, "revisit": False})
    assert PLANNERS.build("greedy").plan(request) == [variant.choose(decision)]


@pytest.mark.parametrize("spec", ["MaxVarMaxMean", {"name": "MaxVar", "scale": "minmax"}])
def test_a_variant_of_the_whole_map_is_scored_one_path_at_a_time(spec):
    decision = sample_decision()
    X = paths(b=2, m=2)
    info = VARIANTS.build(spec).path_information(decision)
    value = info(X)
    assert not info.batched
    for path, v in zip(X, value.tolist(), strict=True):
        assert v == pytest.approx(float(info(path.unsqueeze(0))[0]), rel=1e-12)
    assert torch.isfinite(value).all()
