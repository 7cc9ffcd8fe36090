"""Metrics of the map after every sample (SPEC 7): RMSE, variance, localisation."""

from __future__ import annotations

import torch
from torch import Tensor


def rmse(mean: Tensor, truth: Tensor) -> float:
    """Root mean squared error of the `c` posterior ``mean`` against the `c` ``truth``."""
    return float(torch.sqrt(torch.mean((mean - truth) ** 2)))


def mean_variance(variance: Tensor) -> float:
    """Mean of the `c` posterior variances of ``f`` over the candidates."""
    return float(variance.mean())


def localized(mean: Tensor, candidates: Tensor, sources: Tensor, radius: float = 1.0) -> bool:
    """Whether the candidate of highest posterior mean lies within ``radius`` of a source.

    Args:
        mean: `c` posterior means.
        candidates: `c x d` candidate points.
        sources: `k x d` true source positions (False if `k` is 0).
        radius: Localisation radius in metres (1 m in the study).
    """
    if sources.numel() == 0:
        return False
    best = candidates[int(torch.argmax(mean))]
    return bool(((sources - best).norm(dim=-1) <= radius + 1e-9).any())
