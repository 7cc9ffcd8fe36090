"""Metrics of the map's quality after every sample: RMSE and mean variance."""

from __future__ import annotations

import torch
from torch import Tensor


def rmse(mean: Tensor, truth: Tensor) -> float:
    """Root mean squared error of the `c` posterior ``mean`` against the `c` ``truth``."""
    return float(torch.sqrt(torch.mean((mean - truth) ** 2)))


def mean_variance(variance: Tensor) -> float:
    """Mean of the `c` posterior variances of ``f`` over the candidates."""
    return float(variance.mean())
