"""The squared exponential, ``k(q, q') = sigma_f^2 exp(-|q - q'|^2 / (2 l^2))``: the study's
kernel, the default of every backend."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from gpytorch.kernels import Kernel, RBFKernel, ScaleKernel
from numpy.typing import NDArray
from torch import Tensor

from adaptsamp.models.kernels.map_kernel import MapKernel, SquaredDistances
from adaptsamp.models.priors import Hyperparameters


def squared_exponential(hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
    """``sigma_f^2 exp(-d^2 / (2 l^2))`` from squared distances ``d^2`` of any shape.

    Args:
        hp: Hyperparameters in the units of the distances.
        sqdist: Squared distances, a numpy array or a Tensor.

    Returns:
        The covariances, of the type and shape of ``sqdist``.
    """
    exp = torch.exp if isinstance(sqdist, Tensor) else np.exp
    return hp.outputscale * exp(-0.5 / hp.lengthscale**2 * sqdist)


@dataclass(frozen=True)
class SquaredExponential(MapKernel):
    """The squared exponential (GPyTorch's ``RBFKernel``): infinitely smooth fields.

    It is a product over axes, ``exp(-|p - q|^2 / (2 l^2)) = prod_i exp(-(p_i -
    q_i)^2 / (2 l^2))``, so the sparse backend's lattice takes it.
    """

    separable = True

    def base_module(self, **lengthscale: Any) -> Kernel:
        """GPyTorch's ``RBFKernel``."""
        return RBFKernel(**lengthscale)

    def covariance(self, hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
        """``sigma_f^2 exp(-d^2 / (2 l^2))`` (:func:`squared_exponential`)."""
        return squared_exponential(hp, sqdist)

    def log_lengthscale_gradient(
        self, hp: Hyperparameters, sqdist: NDArray[np.float64], weighted: NDArray[np.float64]
    ) -> float:
        """``sum W K d^2 / l^2``: ``d log k / d log l = d^2 / l^2``."""
        return float(np.vdot(weighted, sqdist) / hp.lengthscale**2)

    def axis_factor(self, a: Tensor, b: Tensor, lengthscale: Tensor | float) -> Tensor:
        """``exp(-(a_i - b_j)^2 / (2 l^2))``."""
        return torch.exp(-0.5 * (a[:, None] - b[None, :]) ** 2 / lengthscale**2)


#: The one squared exponential (it has no options).
SE = SquaredExponential()


def se_kernel(use_priors: bool = True) -> ScaleKernel:
    """The squared exponential as a GPyTorch module, with BoTorch-style hyperpriors.

    Args:
        use_priors: Put the LogNormal lengthscale and Gamma outputscale priors on.
    """
    return SE.module(use_priors)
