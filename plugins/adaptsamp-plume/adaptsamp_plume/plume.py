"""Gas concentration downwind of several steady releases: the Gaussian plume, plus background.

The standard steady-state Gaussian plume with reflection at the ground: a
source at ``s`` releasing ``Q`` (g/s) at height ``H`` into a wind of speed
``u`` (m/s) gives, at a point ``x`` metres downwind and ``y`` metres
crosswind of it, measured at height ``z``,

    C = Q / (2 pi u sigma_y sigma_z) * exp(-y^2 / (2 sigma_y^2))
        * [exp(-(z - H)^2 / (2 sigma_z^2)) + exp(-(z + H)^2 / (2 sigma_z^2))]

for ``x >= 0`` and ``C = 0`` upwind (``x < 0``; the wind carries the gas
faster than it diffuses back). The plume widens downwind by the usual power
laws ``sigma_y = a_y (x + x0)^b_y`` and ``sigma_z = a_z (x + x0)^b_z``, where
``x0`` (the virtual-source distance) keeps the concentration finite at the
release point. Plumes of several sources add, over a uniform background.
"""

from __future__ import annotations

import math
from typing import Annotated

import torch
from torch import Tensor

from adaptsamp.fields import Field
from adaptsamp.options import (
    Finite,
    Interval,
    NonNegative,
    NonNegativeMagnitude,
    Point,
    Positive,
    PositiveMagnitude,
    Speed,
)
from adaptsamp_plume.emitters import emitters

#: A release rate in g/s: (0, 1e6] (a tonne a second).
ReleaseRate = Annotated[Positive, Interval(le=1e6)]
#: A direction in degrees: [-360, 360].
Angle = Annotated[Finite, Interval(ge=-360.0, le=360.0)]
#: A height above the ground in metres: [0, 1e4].
Height = Annotated[NonNegative, Interval(le=1e4)]
#: ``(a, b)`` of a spread ``sigma = a (x + x0)^b``: a in (0, 100] m, b in (0, 3].
Dispersion = tuple[Annotated[Positive, Interval(le=100.0)], Annotated[Positive, Interval(le=3.0)]]
#: The virtual source's distance upwind in metres: (0, 1e4].
VirtualDistance = Annotated[Positive, Interval(le=1e4)]


class GaussianPlume(Field):
    """Concentration (g/m^3) of gas from several steady sources in a uniform wind.

    Args:
        bounds: `2 x 2` Tensor of the workspace bounds.
        sources: Release points ``(x, y)`` in metres, in the workspace.
        release_rates: Release rate ``Q`` of each source, g/s, in (0, 1e6].
        wind_direction_deg: Where the wind blows *to*, in degrees
            counter-clockwise from ``+x`` (90: towards ``+y``), in [-360, 360].
        wind_speed: Wind speed ``u``, m/s, in (0, 100].
        release_height: Height ``H`` of the releases above the ground, m, in [0, 1e4].
        sensor_height: Height ``z`` of the robots' sensor, m, in [0, 1e4].
        dispersion_y: ``(a_y, b_y)`` of the crosswind spread
            ``sigma_y = a_y (x + x0)^b_y``, m: ``a_y`` in (0, 100], ``b_y`` in (0, 3].
        dispersion_z: ``(a_z, b_z)`` of the vertical spread
            ``sigma_z = a_z (x + x0)^b_z``, m, in the same ranges.
        virtual_distance: ``x0``, m, in (0, 1e4]: how far upwind of the release the
            plume would start from a point.
        background: Concentration everywhere, g/m^3, in [0, 1e12].
        noise_variance: Variance of the sensor's noise, (g/m^3)^2, in (0, 1e12].
    """

    unit = "g/m³"
    points: Tensor
    rates: Tensor
    wind: Tensor

    def __init__(
        self,
        bounds: Tensor,
        sources: tuple[Point, ...] = ((2.0, 2.0), (6.0, 6.0)),
        release_rates: tuple[ReleaseRate, ...] = (2.0, 1.5),
        wind_direction_deg: Angle = 90.0,
        wind_speed: Speed = 1.0,
        release_height: Height = 0.5,
        sensor_height: Height = 0.5,
        dispersion_y: Dispersion = (0.4, 0.9),
        dispersion_z: Dispersion = (0.3, 0.85),
        virtual_distance: VirtualDistance = 1.0,
        background: NonNegativeMagnitude = 0.1,
        noise_variance: PositiveMagnitude = 0.01,
    ) -> None:
        super().__init__(bounds, noise_variance)
        points, rates = emitters(self.bounds, sources, release_rates, "release_rates")
        self.register_buffer("points", points)
        self.register_buffer("rates", rates)
        angle = math.radians(wind_direction_deg)
        self.register_buffer(
            "wind",
            torch.tensor(
                [[math.cos(angle), math.sin(angle)], [-math.sin(angle), math.cos(angle)]],
                dtype=torch.float64,
            ),
        )
        self.wind_speed = float(wind_speed)
        self.release_height = float(release_height)
        self.sensor_height = float(sensor_height)
        self.dispersion_y = (float(dispersion_y[0]), float(dispersion_y[1]))
        self.dispersion_z = (float(dispersion_z[0]), float(dispersion_z[1]))
        self.virtual_distance = float(virtual_distance)
        self.background = float(background)

    def evaluate_true(self, X: Tensor) -> Tensor:
        """Noise-free concentration at `batch_shape x 2` locations -> `batch_shape`."""
        # `batch_shape x k x 2`: (downwind, crosswind) offsets from every source.
        offsets = (X.unsqueeze(-2) - self.points) @ self.wind.T
        downwind, crosswind = offsets[..., 0], offsets[..., 1]
        reach = downwind.clamp_min(0.0) + self.virtual_distance
        sigma_y = self.dispersion_y[0] * reach ** self.dispersion_y[1]
        sigma_z = self.dispersion_z[0] * reach ** self.dispersion_z[1]
        z, h = self.sensor_height, self.release_height
        vertical = torch.exp(-((z - h) ** 2) / (2 * sigma_z**2)) + torch.exp(
            -((z + h) ** 2) / (2 * sigma_z**2)
        )
        plume = (
            self.rates
            / (2 * math.pi * self.wind_speed * sigma_y * sigma_z)
            * torch.exp(-(crosswind**2) / (2 * sigma_y**2))
            * vertical
        )
        return self.background + torch.where(downwind >= 0, plume, 0.0).sum(dim=-1)

    @property
    def sources(self) -> Tensor:  # type: ignore[override]
        """`k x 2` Tensor of every release point."""
        return self.points
