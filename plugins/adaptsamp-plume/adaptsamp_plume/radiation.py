"""Radiation from several point sources: inverse-square law with attenuation in air, no shielding.

A source of strength ``S`` (counts/s a detector would read 1 m away, were
there no air) at ``s`` adds, at a detector at ``q`` held ``h`` metres above
the plane of the sources,

    I = S * exp(-mu r) / r^2,    r = sqrt(|q - s|^2 + h^2),

where ``mu`` is the linear attenuation coefficient of air (1/m; about 0.0093
for the 662 keV line of Cs-137 at sea level). Nothing stands between source
and detector (no shielding, no build-up). Sources add over a uniform
background count rate. The detector's height keeps the rate finite over a
source.
"""

from __future__ import annotations

from typing import Annotated

import torch
from torch import Tensor

from adaptsamp.fields import Field
from adaptsamp.options import (
    Interval,
    NonNegative,
    NonNegativeMagnitude,
    Point,
    Positive,
    PositiveMagnitude,
)
from adaptsamp_plume.emitters import emitters


class PointSources(Field):
    """Count rate (counts/s) of a detector near several radioactive point sources.

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds.
        sources: Source positions ``(x, y)`` in metres, in the workspace.
        strengths: ``S`` of each source: counts/s at 1 m without attenuation, in
            (0, 1e12].
        attenuation: ``mu``, the linear attenuation coefficient of air, 1/m, in [0, 10].
        detector_height: ``h``, the detector's height above the sources, m, in (0, 1e4].
        background: Count rate everywhere, counts/s, in [0, 1e12].
        noise_variance: Variance of the measured rate, (counts/s)^2, in (0, 1e12].
    """

    unit = "counts/s"
    points: Tensor
    rates: Tensor

    def __init__(
        self,
        bounds: Tensor,
        sources: tuple[Point, ...] = ((2.0, 11.0), (7.0, 3.0)),
        strengths: tuple[PositiveMagnitude, ...] = (100.0, 60.0),
        attenuation: Annotated[NonNegative, Interval(le=10.0)] = 0.0093,
        detector_height: Annotated[Positive, Interval(le=1e4)] = 1.0,
        background: NonNegativeMagnitude = 5.0,
        noise_variance: PositiveMagnitude = 4.0,
    ) -> None:
        super().__init__(bounds, noise_variance)
        points, rates = emitters(self.bounds, sources, strengths, "strengths")
        self.register_buffer("points", points)
        self.register_buffer("rates", rates)
        self.attenuation = float(attenuation)
        self.detector_height = float(detector_height)
        self.background = float(background)

    def evaluate_true(self, X: Tensor) -> Tensor:
        """Noise-free count rate at `batch_shape x 2` locations -> `batch_shape`."""
        squared = ((X.unsqueeze(-2) - self.points) ** 2).sum(dim=-1) + self.detector_height**2
        r = squared.sqrt()
        return self.background + (self.rates * torch.exp(-self.attenuation * r) / squared).sum(-1)

    @property
    def sources(self) -> Tensor:  # type: ignore[override]
        """`k x 2` Tensor of every source."""
        return self.points
