"""The IPP benchmark's metric: the posterior's uncertainty over the area of interest.

The area of interest is where the map's upper confidence bound reaches a
threshold: the points whose posterior ``mean + beta * std >= threshold`` (the
benchmark's: ``beta`` 1, ``threshold`` 0.4 of a field scaled to a maximum of 1).
Its metric is the trace of the posterior covariance restricted to those points,
the sum of their posterior variances: small when the map is sure everywhere the
field may be high.
"""

from __future__ import annotations

from torch import Tensor

#: The benchmark's threshold and confidence multiplier of the area of interest.
INTEREST_THRESHOLD = 0.4
INTEREST_BETA = 1.0


def interest_area(
    mean: Tensor,
    variance: Tensor,
    threshold: float = INTEREST_THRESHOLD,
    beta: float = INTEREST_BETA,
) -> Tensor:
    """`c` bool Tensor: the points whose ``mean + beta * sqrt(variance) >= threshold``.

    Args:
        mean: `c` Tensor of posterior means over the evaluation points.
        variance: `c` Tensor of their posterior variances of ``f`` (negative rounding
            counts as 0).
        threshold: The level the upper bound must reach.
        beta: How many standard deviations the upper bound lies above the mean.
    """
    std = variance.clamp_min(0.0).sqrt()
    return mean + beta * std >= threshold


def interest_trace(
    mean: Tensor,
    variance: Tensor,
    threshold: float = INTEREST_THRESHOLD,
    beta: float = INTEREST_BETA,
) -> float:
    """The trace of the posterior covariance over the area of interest: the sum of the
    `c` ``variance`` at the points of :func:`interest_area` (0 if there are none)."""
    inside = interest_area(mean, variance, threshold, beta)
    return float(variance.clamp_min(0.0)[inside].sum())
