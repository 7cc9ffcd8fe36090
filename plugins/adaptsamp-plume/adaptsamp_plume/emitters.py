"""What the fields of this package share: several emitters, each a position and a rate."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor

from adaptsamp.fields import source_points
from adaptsamp.located import LocatedError


def emitters(
    bounds: Tensor, sources: Sequence[Sequence[float]], rates: Sequence[float], name: str
) -> tuple[Tensor, Tensor]:
    """The `k x 2` source positions and their `k` rates, checked against each other.

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds.
        sources: `k` points, distinct and in the workspace.
        rates: One positive finite rate per source.
        name: The option that holds ``rates`` (for messages).

    Raises:
        LocatedError: At the option's key: a bad source, or not one positive rate per
            source (a ``ValueError``).
    """
    points = source_points(sources, bounds)
    values = torch.as_tensor(rates, dtype=torch.float64).reshape(-1)
    if values.shape[0] != points.shape[0]:
        message = f"has {values.shape[0]} values for {points.shape[0]} sources"
        raise LocatedError((name,), message, list(rates))
    if not bool((torch.isfinite(values) & (values > 0)).all()):
        message = f"must all be finite and > 0, got {values.tolist()}"
        raise LocatedError((name,), message, list(rates))
    return points, values
