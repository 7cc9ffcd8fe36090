"""Metrics of the map's quality: RMSE, mean variance, and the NLPD of the truth."""

from __future__ import annotations

import torch
from torch import Tensor


def rmse(mean: Tensor, truth: Tensor) -> float:
    """Root mean squared error of the `c` posterior ``mean`` against the `c` ``truth``."""
    return float(torch.sqrt(torch.mean((mean - truth) ** 2)))


def mean_variance(variance: Tensor) -> float:
    """Mean of the `c` posterior variances of ``f`` over the candidates."""
    return float(variance.mean())


def nlpd(mean: Tensor, variance: Tensor, truth: Tensor, floor: float = 1e-12) -> float:
    """Negative log predictive density of the truth under the map's posterior of ``f``.

    Per candidate ``i``, ``0.5 log(2 pi s_i^2) + (t_i - m_i)^2 / (2 s_i^2)``, the
    negative log of the Gaussian density ``N(t_i; m_i, s_i^2)``; averaged over the
    candidates. Lower is better; unlike the RMSE it also scores the variances: a
    map that is wrong and sure of itself pays more than one that is wrong and
    says so. In the field's units: a shift of the units by a factor ``a`` adds
    ``log a``.

    Args:
        mean: `c` posterior means of ``f``.
        variance: `c` posterior variances of ``f`` (floored at ``floor``).
        truth: `c` noise-free values of the field.
        floor: The smallest variance taken, so that a variance of 0 scores finitely.
    """
    s2 = variance.to(torch.float64).clamp_min(floor)
    error = truth.to(torch.float64) - mean.to(torch.float64)
    return float(torch.mean(0.5 * torch.log(2 * torch.pi * s2) + error**2 / (2 * s2)))
