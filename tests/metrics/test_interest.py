"""The trace of the posterior covariance over the area of interest, against a hand
computation: by the numbers, and on a real GP's posterior over a small grid."""

from __future__ import annotations

import math

import pytest
import torch
from botorch.models import SingleTaskGP
from gpytorch.kernels import RBFKernel

from adaptsamp.metrics import interest_area, interest_trace

D = torch.float64


def test_the_area_and_its_trace_by_hand():
    mean = torch.tensor([0.9, 0.35, 0.1, 0.39, -0.25, 0.4], dtype=D)
    variance = torch.tensor([0.01, 0.0036, 0.04, 0.0, 0.5625, 0.0], dtype=D)
    # mean + std: 1.0, 0.41, 0.3, 0.39, 0.5, 0.4 -> in, in, out, out (certain and below),
    # in (uncertain enough), in (on the threshold, certain).
    assert interest_area(mean, variance).tolist() == [True, True, False, False, True, True]
    assert interest_trace(mean, variance) == pytest.approx(0.01 + 0.0036 + 0.5625 + 0.0)
    # A stricter threshold and a wider bound.
    assert interest_trace(mean, variance, threshold=0.5) == pytest.approx(0.01 + 0.5625)
    assert interest_trace(mean, variance, threshold=0.5, beta=2.0) == pytest.approx(
        0.01 + 0.04 + 0.5625
    )


def test_no_point_of_interest_gives_zero():
    mean = torch.zeros(4, dtype=D)
    assert interest_trace(mean, torch.full((4,), 0.01, dtype=D)) == 0.0


def test_a_real_gp_posterior_on_a_3_by_3_grid_by_hand():
    # One noisy measurement y = 1 at the grid's centre; an RBF kernel of outputscale 1
    # (no scale kernel), lengthscale 0.5, noise 0.01, zero mean.
    side = torch.tensor([0.0, 0.5, 1.0], dtype=D)
    gy, gx = torch.meshgrid(side, side, indexing="ij")
    grid = torch.stack([gx.reshape(-1), gy.reshape(-1)], dim=-1)
    x0 = torch.tensor([[0.5, 0.5]], dtype=D)
    model = SingleTaskGP(
        x0, torch.ones(1, 1, dtype=D), torch.full((1, 1), 0.01, dtype=D),
        covar_module=RBFKernel(), outcome_transform=None,
    )  # fmt: skip
    model.covar_module.lengthscale = 0.5
    model.mean_module.constant.data.fill_(0.0)
    model.eval()
    with torch.no_grad():
        posterior = model.posterior(grid)
    mean, variance = posterior.mean.reshape(-1), posterior.variance.reshape(-1)

    # By hand: k(d) = exp(-d^2 / (2 * 0.25)); centre d = 0, edges' middles d = 0.5,
    # corners d = sqrt(0.5).
    def k(d2: float) -> float:
        return math.exp(-d2 / 0.5)

    gain = 1.0 / (1.0 + 0.01)
    hand = {0.0: (k(0.0) * gain, 1 - k(0.0) ** 2 * gain)}
    hand[0.25] = (k(0.25) * gain, 1 - k(0.25) ** 2 * gain)
    hand[0.5] = (k(0.5) * gain, 1 - k(0.5) ** 2 * gain)
    d2 = ((grid - x0) ** 2).sum(-1).tolist()
    torch.testing.assert_close(mean, torch.tensor([hand[r][0] for r in d2], dtype=D))
    torch.testing.assert_close(variance, torch.tensor([hand[r][1] for r in d2], dtype=D))
    # Upper bounds (mean + std): centre 0.990 + 0.0995 = 1.090, edges' middles 0.601 + 0.797
    # = 1.398, corners 0.364 + 0.931 = 1.295: all in at 0.4; at 1.2 the centre drops out,
    # at 1.3 the corners too.
    total = sum(hand[r][1] for r in d2)
    middles, corners = 4 * hand[0.25][1], 4 * hand[0.5][1]
    assert interest_trace(mean, variance) == pytest.approx(total)
    assert interest_trace(mean, variance, threshold=1.2) == pytest.approx(middles + corners)
    assert interest_trace(mean, variance, threshold=1.3) == pytest.approx(middles)
