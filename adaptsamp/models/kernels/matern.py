"""The Matern family, ``nu`` = 1/2, 3/2, 5/2: fields rougher than the squared exponential's.

With ``z = sqrt(2 nu) |q - q'| / l``,

- ``nu = 1/2``: ``k = sigma_f^2 exp(-z)`` (exponential: continuous, nowhere smooth);
- ``nu = 3/2``: ``k = sigma_f^2 (1 + z) exp(-z)`` (once differentiable);
- ``nu = 5/2``: ``k = sigma_f^2 (1 + z + z^2 / 3) exp(-z)`` (twice differentiable),

GPyTorch's ``MaternKernel``. Writing ``k = sigma_f^2 p(z) exp(-z)``, ``d log k /
d log l = z (p(z) - p'(z)) / p(z)``: ``z``, ``z^2 / (1 + z)`` and ``z^2 (1 + z) /
(3 p(z))``.

The isotropic Matern kernel is not a product over axes, so the sparse backend's
Kronecker lattice cannot take it (the product of 1-D Matern kernels is another,
anisotropic kernel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import torch
from gpytorch.kernels import Kernel, MaternKernel
from numpy.typing import NDArray
from torch import Tensor

from adaptsamp.models.kernels.map_kernel import MapKernel, SquaredDistances
from adaptsamp.models.priors import Hyperparameters

#: The smoothness parameters offered: those with a closed form.
Smoothness = Literal[0.5, 1.5, 2.5]  # type: ignore[valid-type]


@dataclass(frozen=True)
class Matern(MapKernel):
    """The Matern kernel of smoothness ``nu`` (GPyTorch's ``MaternKernel``).

    Args:
        nu: Smoothness: 0.5 (exponential), 1.5 or 2.5.
    """

    nu: Smoothness = 2.5

    def __post_init__(self) -> None:
        if self.nu not in (0.5, 1.5, 2.5):
            raise ValueError(f"nu must be 0.5, 1.5 or 2.5, got {self.nu!r}")

    def base_module(self, **lengthscale: Any) -> Kernel:
        """GPyTorch's ``MaternKernel(nu)``."""
        return MaternKernel(nu=self.nu, **lengthscale)

    def _scaled_distance(self, hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
        """``z = sqrt(2 nu) d / l``."""
        root = torch.sqrt if isinstance(sqdist, Tensor) else np.sqrt
        return root(sqdist) * (math.sqrt(2 * self.nu) / hp.lengthscale)

    def _polynomial(self, z: SquaredDistances) -> SquaredDistances | float:
        """``p(z)``."""
        if self.nu == 0.5:
            return 1.0
        if self.nu == 1.5:
            return 1.0 + z
        return 1.0 + z + z * z / 3.0

    def covariance(self, hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
        """``sigma_f^2 p(z) exp(-z)``."""
        z = self._scaled_distance(hp, sqdist)
        exp = torch.exp if isinstance(z, Tensor) else np.exp
        return hp.outputscale * self._polynomial(z) * exp(-z)

    def log_lengthscale_gradient(
        self, hp: Hyperparameters, sqdist: NDArray[np.float64], weighted: NDArray[np.float64]
    ) -> float:
        """``sum W K z (p - p') / p``."""
        z = self._scaled_distance(hp, sqdist)
        if self.nu == 0.5:
            slope = z
        elif self.nu == 1.5:
            slope = z * z / (1.0 + z)
        else:
            slope = z * z * (1.0 + z) / (3.0 + 3.0 * z + z * z)
        return float(np.vdot(weighted, slope))


def matern_kernel(nu: Smoothness = 2.5, use_priors: bool = True) -> Any:
    """A scaled Matern kernel of smoothness ``nu`` with the map's hyperpriors (GPyTorch).

    Args:
        nu: Smoothness: 0.5, 1.5 or 2.5.
        use_priors: Put the LogNormal lengthscale and Gamma outputscale priors on.
    """
    return Matern(nu).module(use_priors)
