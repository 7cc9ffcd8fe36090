"""The map's quality metrics against hand computations."""

import math

import pytest
import torch

from adaptsamp.metrics import nlpd, rmse


def test_nlpd_is_the_mean_negative_log_density_of_the_truth():
    mean = torch.tensor([1.0, 2.0, -1.0])
    variance = torch.tensor([0.25, 4.0, 1.0])
    truth = torch.tensor([1.5, 2.0, 1.0])
    # -log N(t; m, s2) = 0.5 log(2 pi s2) + (t - m)^2 / (2 s2), by hand per candidate:
    by_hand = [
        0.5 * math.log(2 * math.pi * 0.25) + 0.25 / 0.5,  # error 0.5, s2 0.25
        0.5 * math.log(2 * math.pi * 4.0),  # no error
        0.5 * math.log(2 * math.pi) + 4.0 / 2,  # error 2, s2 1
    ]
    assert nlpd(mean, variance, truth) == pytest.approx(sum(by_hand) / 3, abs=1e-12)


def test_nlpd_is_scipys_normal_logpdf():
    stats = pytest.importorskip("scipy.stats")
    g = torch.Generator().manual_seed(0)
    mean, truth = torch.randn(50, generator=g), torch.randn(50, generator=g)
    variance = torch.rand(50, generator=g) + 0.1
    expected = -stats.norm.logpdf(truth.numpy(), mean.numpy(), variance.sqrt().numpy()).mean()
    assert nlpd(mean, variance, truth) == pytest.approx(float(expected), rel=1e-6)


def test_a_sure_wrong_map_scores_worse_than_an_unsure_one_with_the_same_rmse():
    mean, truth = torch.zeros(4), torch.ones(4)
    sure, unsure = torch.full((4,), 0.01), torch.full((4,), 1.0)
    assert rmse(mean, truth) == 1.0
    assert nlpd(mean, sure, truth) > nlpd(mean, unsure, truth)


def test_a_zero_variance_is_floored_so_the_score_is_finite():
    value = nlpd(torch.zeros(2), torch.zeros(2), torch.zeros(2), floor=1e-6)
    assert value == pytest.approx(0.5 * math.log(2 * math.pi * 1e-6))
