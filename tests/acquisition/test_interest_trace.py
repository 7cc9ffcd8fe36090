import unittest

import pytest
import torch

from adaptsamp.acquisition import (
    VARIANTS,
    InterestTrace,
    InterestTraceInformation,
    PosteriorCovariance,
)
from adaptsamp.planners import LookaheadPlanner, PathBuilder
from adaptsamp.testing import VariantTestCase
from adaptsamp.testing.planners import SAMPLES, sample_request, unit_square_map
from adaptsamp.workspace import DTYPE


class TestInterestTraceVariant(VariantTestCase, unittest.TestCase):
    def create_variant(self):
        return VARIANTS.build("InterestTrace")


def area_variance(samples, area):
    """The summed posterior variance over ``area`` of a fresh map holding ``samples``."""
    model = unit_square_map(samples).model()
    return float(model.posterior(area.unsqueeze(-2)).variance.sum())


def as_samples(points):
    return [(tuple(p), 0.0) for p in points.tolist()]


def test_the_reduction_is_the_variance_a_refitted_map_loses():
    model = unit_square_map().model()
    C = unit_square_map().candidates
    acqf = InterestTrace(model, C)
    area = C[acqf.interest]
    X = torch.rand(3, 4, 2, generator=torch.Generator().manual_seed(0), dtype=DTYPE)
    reduction = acqf.path_information()(X)
    before = area_variance(SAMPLES, area)
    for path, value in zip(X, reduction.tolist(), strict=True):
        after = area_variance(SAMPLES + as_samples(path), area)
        assert value == pytest.approx(before - after, abs=1e-8)


def test_pending_points_count_as_measured():
    model = unit_square_map().model()
    C = unit_square_map().candidates
    pending = torch.tensor([[0.2, 0.8], [0.7, 0.7]], dtype=DTYPE)
    acqf = InterestTrace(model, C, pending)
    area = C[acqf.interest]
    X = torch.tensor([[[0.3, 0.3], [0.6, 0.9]]], dtype=DTYPE)
    before = area_variance(SAMPLES + as_samples(pending), area)
    after = area_variance(SAMPLES + as_samples(pending) + as_samples(X[0]), area)
    assert float(acqf.path_information()(X)[0]) == pytest.approx(before - after, abs=1e-8)
    # And the interest area is judged with them measured.
    cov = PosteriorCovariance(model, pending)
    mean = model.posterior(C.unsqueeze(-2)).mean.reshape(-1)
    expected = mean + cov.variance(C).clamp_min(0).sqrt() >= 0.4
    assert torch.equal(acqf.interest, expected)


def test_fantasised_planning_equals_the_map_conditioned_on_the_plan():
    request = sample_request(budget=3.0)
    plan = LookaheadPlanner(depth=4, beam=64).plan(request)
    builder = PathBuilder(request)
    path = builder.through(plan)
    points = builder.points(path)
    assert len(points) >= 4
    information = request.information
    assert isinstance(information, InterestTraceInformation)
    before = area_variance(SAMPLES, information.area)
    after = area_variance(SAMPLES + as_samples(points), information.area)
    assert float(builder.score([path])[0]) == pytest.approx(before - after, abs=1e-8)


def test_one_candidate_is_the_acquisitions_value():
    model = unit_square_map().model()
    C = unit_square_map().candidates
    acqf = InterestTrace(model, C)
    with torch.no_grad():
        single = acqf(C.unsqueeze(-2))
    assert torch.allclose(single, acqf.path_information()(C.unsqueeze(-2)), rtol=0, atol=0)
    # A measured point brings (almost) nothing; an unmeasured one more.
    assert float(acqf(torch.tensor([[[0.5, 0.6]]], dtype=DTYPE))) < 1e-6
    assert float(acqf(torch.tensor([[[0.0, 1.0]]], dtype=DTYPE))) > 0.5


def test_the_generic_covariance_is_the_fast_one():
    # GPyTorch rounds noise up to 1e-6: compare where both have the same.
    model = unit_square_map(noise=1e-4).model()
    exact = model.exact  # a SingleTaskGP with the same posterior
    gen = torch.Generator().manual_seed(1)
    P = torch.rand(5, 2, generator=gen, dtype=DTYPE)
    Q = torch.rand(7, 2, generator=gen, dtype=DTYPE)
    pending = torch.rand(2, 2, generator=gen, dtype=DTYPE)
    for pend in (None, pending):
        fast, generic = PosteriorCovariance(model, pend), PosteriorCovariance(exact, pend)
        assert fast.fast and not generic.fast
        assert torch.allclose(fast(P, Q), generic(P, Q), atol=1e-7)
        X = torch.rand(3, 4, 2, generator=gen, dtype=DTYPE)
        assert torch.allclose(fast.joint(X), generic.joint(X), atol=1e-7)


def test_information_is_the_same_on_any_backend_and_with_the_points_kept():
    model = unit_square_map(noise=1e-4).model()
    C = unit_square_map().candidates
    X = torch.rand(6, 3, 2, generator=torch.Generator().manual_seed(2), dtype=DTYPE)
    fast = InterestTrace(model, C).path_information()
    generic = InterestTrace(model.exact, C, threshold=0.4).path_information()
    first = fast(X)
    assert torch.allclose(first, generic(X), atol=1e-6)
    assert torch.equal(fast(X), first)  # again, from the kept rows
    assert torch.equal(fast(X[:2]), first[:2])


def test_an_area_of_no_interest_is_every_candidate():
    model = unit_square_map().model()
    C = unit_square_map().candidates
    acqf = InterestTrace(model, C, threshold=1e6)
    assert bool(acqf.interest.all())
    near_the_peak = InterestTrace(model, C, threshold=0.5, beta=0.0).interest
    assert 0 < int(near_the_peak.sum()) < len(C)


def test_a_path_measuring_a_point_twice_is_scored():
    model = unit_square_map().model()
    C = unit_square_map().candidates
    info = InterestTrace(model, C).path_information()
    once = info(torch.tensor([[[0.2, 0.9]]], dtype=DTYPE))
    twice = info(torch.tensor([[[0.2, 0.9], [0.2, 0.9]]], dtype=DTYPE))
    assert torch.isfinite(twice).all()
    assert float(twice) == pytest.approx(float(once), rel=1e-4)


def test_its_options_are_bounded():
    with pytest.raises(Exception, match="beta"):
        VARIANTS.component({"name": "InterestTrace", "beta": -1.0})
    with pytest.raises(Exception, match="threshold"):
        VARIANTS.component({"name": "InterestTrace", "threshold": float("nan")})
