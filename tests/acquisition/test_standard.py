"""The standard acquisitions on both map backends: same values, same argmax, pending points."""

from __future__ import annotations

import unittest

import pytest
import torch
from botorch.acquisition.knowledge_gradient import qKnowledgeGradient
from botorch.sampling.normal import SobolQMCNormalSampler

from adaptsamp.acquisition import (
    UCB,
    IntegratedVariance,
    MaxValueEntropy,
    PosteriorStdDev,
    choose_candidate,
    condition_on_pending,
)
from adaptsamp.fields import WiFiPathLoss
from adaptsamp.models import BoTorchLoopMap, GPMap, Hyperparameters
from adaptsamp.testing import AcquisitionTestCase
from adaptsamp.testing.cases import WORKSPACE
from adaptsamp.workspace import Workspace

D = torch.float64
WS = Workspace()
C = WS.candidates()
ALL = torch.ones(len(C), dtype=torch.bool)
HP = Hyperparameters(lengthscale=0.21, outputscale=1.7, noise=0.004)
ACQUISITIONS = {
    "UCB": lambda model, pending: UCB(model, C, pending, beta=4.0),
    "PosteriorStdDev": lambda model, pending: PosteriorStdDev(model, C, pending),
    "IntegratedVariance": lambda model, pending: IntegratedVariance(model, C, pending),
    "MaxValueEntropy": lambda model, pending: MaxValueEntropy(
        model, C, pending, num_y_samples=32, num_fantasies=4, seed=3
    ),
}
PENDING = C[[3, 77]]


def samples(seed: int = 1, n_distinct: int = 25, replicate: int = 10):
    g = torch.Generator().manual_seed(seed)
    field = WiFiPathLoss(WS.bounds, source=(4.0, 7.0))
    X = C[torch.randint(0, len(C), (n_distinct,), generator=g)]
    X = torch.cat([X, X[:1].repeat(replicate, 1)])  # MaxMean's habit
    return X, field(X, generator=g)


def both_backends(hp: Hyperparameters | None = HP, seed: int = 1) -> dict:
    """The fast and the botorch backend on the same samples, at ``hp`` (or each its own fit)."""
    X, Y = samples(seed)
    maps = {"fast": GPMap(WS.bounds, C), "botorch": BoTorchLoopMap(WS.bounds, C)}
    for m in maps.values():
        for x, y in zip(X, Y, strict=True):
            m.add(x, float(y))
        if hp is None:
            assert m.refit()
    if hp is not None:
        maps["fast"].hp = hp
        maps["botorch"].set_hyperparameters(hp)
    return {name: m.model() for name, m in maps.items()}


def values_and_choice(acqf) -> tuple[torch.Tensor, int]:
    with torch.no_grad():
        return acqf(C.unsqueeze(-2)), choose_candidate(acqf, C, ALL)


@pytest.fixture(scope="module")
def models():
    return both_backends()


@pytest.mark.parametrize("pending", [None, PENDING], ids=["no pending", "pending"])
@pytest.mark.parametrize("name", list(ACQUISITIONS))
def test_same_values_and_argmax_on_both_backends(models, name, pending):
    (fast, i), (ref, j) = (
        values_and_choice(ACQUISITIONS[name](models[b], pending)) for b in ("fast", "botorch")
    )
    assert fast.shape == (len(C),)
    torch.testing.assert_close(fast, ref, rtol=1e-6, atol=1e-8)
    assert i == j == int(fast.argmax())


@pytest.mark.slow
@pytest.mark.parametrize("name", ["UCB", "IntegratedVariance", "MaxValueEntropy"])
def test_same_argmax_when_each_backend_fits_its_own_hyperparameters(name):
    models = both_backends(hp=None, seed=4)
    (fast, i), (ref, j) = (
        values_and_choice(ACQUISITIONS[name](models[b], None)) for b in ("fast", "botorch")
    )
    assert i == j
    torch.testing.assert_close(fast, ref, rtol=1e-3, atol=1e-3)


def test_small_knowledge_gradient_same_argmax_on_both_backends(models):
    # One-shot qKG with 4 fantasies, evaluated at every candidate with the
    # fantasies' maximisers fixed at the four best posterior means.
    best = models["fast"].posterior(C.unsqueeze(-2)).mean.reshape(-1).topk(4).indices
    X = torch.cat([C.unsqueeze(-2), C[best].expand(len(C), 4, 2)], dim=-2)
    values = []
    for backend in ("fast", "botorch"):
        sampler = SobolQMCNormalSampler(torch.Size([4]), seed=0)
        acqf = qKnowledgeGradient(models[backend], num_fantasies=None, sampler=sampler)
        with torch.no_grad():
            values.append(acqf(X))
    torch.testing.assert_close(values[0], values[1], rtol=1e-6, atol=1e-8)
    assert int(values[0].argmax()) == int(values[1].argmax())


def test_ucb_and_std_dev_are_their_formulas(models):
    model = models["fast"]
    post = model.posterior(C.unsqueeze(-2))
    mean, sigma = post.mean.reshape(-1), post.variance.reshape(-1).sqrt()
    with torch.no_grad():
        torch.testing.assert_close(UCB(model, C, beta=9.0)(C.unsqueeze(-2)), mean + 3.0 * sigma)
        torch.testing.assert_close(PosteriorStdDev(model, C)(C.unsqueeze(-2)), sigma)


def test_integrated_variance_is_the_mean_variance_after_one_more_measurement(models):
    model = models["fast"]
    acqf = IntegratedVariance(model, C)
    for i in (0, 40, 149):
        x = C[i : i + 1]
        after = model.condition_on_observations(x, torch.tensor([[-50.0]], dtype=D))
        with torch.no_grad():
            mean_var = after.posterior(C.unsqueeze(-2)).variance.mean()
            assert float(acqf(x.unsqueeze(0))) == pytest.approx(-float(mean_var), rel=1e-9)


def test_pending_points_count_as_measured_and_keep_the_mean(models):
    model = models["fast"]
    believer = condition_on_pending(model, PENDING)
    with torch.no_grad():
        before, after = model.posterior(C.unsqueeze(-2)), believer.posterior(C.unsqueeze(-2))
    torch.testing.assert_close(after.mean, before.mean, rtol=0, atol=1e-9)
    assert bool((after.variance <= before.variance + 1e-12).all())
    assert bool((after.variance[[3, 77]] < 0.5 * before.variance[[3, 77]]).all())
    assert condition_on_pending(model, None) is model
    assert condition_on_pending(model, C[:0]) is model
    # Pending points steer exploration away from where others are heading.
    plain = choose_candidate(PosteriorStdDev(model, C), C, ALL)
    steered = choose_candidate(PosteriorStdDev(model, C, C[plain : plain + 1]), C, ALL)
    assert steered != plain


def test_max_value_entropy_is_seeded_and_leaves_the_global_rng_alone(models):
    state = torch.get_rng_state()

    def mes(seed: int) -> torch.Tensor:
        acqf = MaxValueEntropy(
            models["fast"], C, PENDING, num_y_samples=32, num_fantasies=2, seed=seed
        )
        with torch.no_grad():
            return acqf(C.unsqueeze(-2))

    a, b, c = mes(5), mes(5), mes(6)
    assert torch.equal(a, b)
    assert not torch.equal(a, c)
    assert torch.equal(torch.get_rng_state(), state)


class TestUCB(AcquisitionTestCase, unittest.TestCase):
    def create_acquisition(self, model):
        return UCB(model, WORKSPACE.candidates(), beta=2.0)


class TestPosteriorStdDev(AcquisitionTestCase, unittest.TestCase):
    def create_acquisition(self, model):
        return PosteriorStdDev(model, WORKSPACE.candidates())


class TestIntegratedVariance(AcquisitionTestCase, unittest.TestCase):
    def create_acquisition(self, model):
        return IntegratedVariance(model, WORKSPACE.candidates())


class TestMaxValueEntropy(AcquisitionTestCase, unittest.TestCase):
    def create_acquisition(self, model):
        return MaxValueEntropy(model, WORKSPACE.candidates(), num_y_samples=32)
