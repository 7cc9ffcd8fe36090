"""A hot spot: a Gaussian bump of temperature over the ambient (an adaptsamp field plugin)."""

import torch
from torch import Tensor

from adaptsamp.fields import Field
from adaptsamp.options import Finite, Point, Positive


class HotSpot(Field):
    """Temperature (deg C) ``ambient + rise * exp(-|q - source|^2 / (2 width^2))``.

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds.
        source: The hot spot's centre, m (the point to localise).
        rise: Degrees above the ambient at the centre.
        width: The bump's standard deviation, m.
        ambient: The temperature far from it, deg C.
        noise_variance: Of one measurement, deg C^2.
    """

    unit = "°C"

    def __init__(
        self,
        bounds: Tensor,
        source: Point = (6.0, 9.0),
        rise: Positive = 15.0,
        width: Positive = 2.0,
        ambient: Finite = 20.0,
        noise_variance: Positive = 0.25,
    ) -> None:
        super().__init__(bounds, noise_variance)
        self.register_buffer("centre", torch.tensor(source, dtype=torch.float64))
        self.rise, self.width, self.ambient = rise, width, ambient

    def evaluate_true(self, X: Tensor) -> Tensor:
        squared = ((X - self.centre) ** 2).sum(dim=-1)
        return self.ambient + self.rise * torch.exp(-squared / (2 * self.width**2))

    @property
    def sources(self) -> Tensor:
        return self.centre.unsqueeze(0)
