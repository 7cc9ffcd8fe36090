"""A sum of random Gaussian bumps: the field of the adaptive-IPP benchmark task.

An instance is drawn from its ``instance`` seed on the unit square (stretched to the
workspace's rectangle): a number of bumps uniform in ``[min_bumps, max_bumps]``,
each with a centre ``(mx, my)`` uniform on the square and a spread ``s`` per axis
uniform in ``[min_spread, max_spread]``. A bump is the axis-aligned Gaussian density

    exp(-((x - mx)^2 / sqrt(s_x) + (y - my)^2 / sqrt(s_y)) / 2) / (2 pi sqrt(s_x) sqrt(s_y))

(a variance ``sqrt(s)``, a standard deviation ``s^(1/4)``, per axis), and the field
is their sum scaled so that its maximum over the ``grid x grid`` evaluation grid of
the square (its corners included) is 1. Measurements are noise-free unless
``noise_variance`` says otherwise (1e-10 keeps a GP's noise term positive).
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
import pydantic
import torch
from torch import Tensor

from adaptsamp.fields.field import Field
from adaptsamp.options import Count, Interval, NonNegativeMagnitude, Positive, Seed

#: How many bumps an instance may have: [1, 1000].
BumpCount = Annotated[Count, Interval(le=1_000)]
#: A bump's spread ``s`` on the unit square: (0, 1] (a standard deviation of ``s^(1/4)``).
Spread = Annotated[Positive, Interval(le=1.0)]
#: The side of the evaluation grid the field is scaled on: [2, 1000] points.
GridSide = Annotated[int, pydantic.Strict(), pydantic.Field(ge=2, le=1_000)]


class GaussianBumps(Field):
    """A sum of random axis-aligned Gaussian bumps, scaled to a maximum of 1.

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds (the unit square of the bumps,
            stretched to them).
        instance: Which instance: the seed its bumps are drawn from, in [0, 2**64).
        min_bumps: The fewest bumps an instance has, in [1, 1000].
        max_bumps: The most bumps an instance has, in [1, 1000], at least ``min_bumps``.
        min_spread: The smallest spread ``s`` of a bump on either axis, in (0, 1].
        max_spread: The largest spread ``s``, in (0, 1], at least ``min_spread``.
        grid: The side of the evaluation grid whose maximum is scaled to 1, in [2, 1000].
        noise_variance: Variance of a measurement's Gaussian noise, in [0, 1e12].

    Attributes:
        centres: `b x 2` Tensor of the bumps' centres on the unit square.
        spreads: `b x 2` Tensor of their spreads ``s`` per axis.
        peak: The unscaled sum's maximum over the evaluation grid, which the field is
            divided by.
    """

    unit = ""
    centres: Tensor
    spreads: Tensor

    def __init__(
        self,
        bounds: Tensor,
        instance: Seed = 0,
        min_bumps: BumpCount = 8,
        max_bumps: BumpCount = 12,
        min_spread: Spread = 5e-5,
        max_spread: Spread = 2e-4,
        grid: GridSide = 30,
        noise_variance: NonNegativeMagnitude = 1e-10,
    ) -> None:
        super().__init__(bounds, noise_variance)
        if min_bumps > max_bumps:
            raise ValueError(f"min_bumps ({min_bumps}) must be at most max_bumps ({max_bumps})")
        if min_spread > max_spread:
            raise ValueError(
                f"min_spread ({min_spread:g}) must be at most max_spread ({max_spread:g})"
            )
        rng = np.random.default_rng(instance)
        count = int(rng.integers(min_bumps, max_bumps, endpoint=True))
        centres = rng.uniform(0.0, 1.0, size=(count, 2))
        spreads = rng.uniform(min_spread, max_spread, size=(count, 2))
        self.instance = int(instance)
        self.register_buffer("centres", torch.as_tensor(centres, dtype=torch.float64))
        self.register_buffer("spreads", torch.as_tensor(spreads, dtype=torch.float64))
        self.grid = int(grid)
        self.peak = 1.0
        self.peak = float(self.evaluate_true(self.evaluation_grid()).max())

    @property
    def num_bumps(self) -> int:
        """How many bumps the instance has."""
        return int(self.centres.shape[0])

    def evaluation_grid(self) -> Tensor:
        """`grid^2 x 2` Tensor: the evaluation grid over the workspace, row by row (``y``
        outer, ``x`` inner), its corners the workspace's."""
        lo, hi = self.bounds
        side = torch.arange(self.grid, dtype=torch.float64) / (self.grid - 1)
        gy, gx = torch.meshgrid(side, side, indexing="ij")
        unit = torch.stack([gx.reshape(-1), gy.reshape(-1)], dim=-1)
        return lo + unit * (hi - lo)

    def evaluate_true(self, X: Tensor) -> Tensor:
        """The scaled sum of the bumps at `batch_shape x 2` locations -> `batch_shape`."""
        lo, hi = self.bounds
        unit = (X.to(torch.float64) - lo) / (hi - lo)
        variance = self.spreads.sqrt()  # b x 2: sqrt(s) per axis
        d2 = (unit.unsqueeze(-2) - self.centres) ** 2 / variance  # batch x b x 2
        norm = 2 * math.pi * variance.prod(dim=-1).sqrt()  # b
        return (torch.exp(-d2.sum(dim=-1) / 2) / norm).sum(dim=-1) / self.peak
