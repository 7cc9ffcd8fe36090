"""What a map's kernel gives every backend: one covariance, in each form a backend evaluates.

A :class:`MapKernel` is a stationary, isotropic kernel ``k(q, q') = sigma_f^2
r(|q - q'| / l)`` of the map's three hyperparameters (lengthscale ``l``, signal
variance ``sigma_f^2``; the noise ``s^2`` is the likelihood's). It is written
once, and each backend takes the form it needs from it:

- :meth:`MapKernel.module`: the GPyTorch module BoTorch models compose
  (``ScaleKernel`` of the base kernel, with the hyperpriors and constraints of
  :mod:`adaptsamp.models.priors`);
- :meth:`MapKernel.covariance`: the closed form on squared distances (numpy
  arrays for the fast path's fits and posterior, tensors for its BoTorch model),
  and :meth:`MapKernel.log_lengthscale_gradient`, what the fits' analytic
  gradient needs of it;
- :meth:`MapKernel.axis_factor`: the 1-D factor of a kernel that is a product
  over axes (:attr:`MapKernel.separable`), from which the sparse backend's
  lattice builds its Kronecker products.

Tests hold :meth:`~MapKernel.covariance` to :meth:`~MapKernel.module`, and the
fast path's posterior and likelihood built on it to ``SingleTaskGP`` with the
same module, for each registered kernel.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, TypeVar

import numpy as np
from gpytorch.constraints import GreaterThan
from gpytorch.kernels import Kernel, ScaleKernel
from gpytorch.priors import GammaPrior, LogNormalPrior
from numpy.typing import NDArray
from torch import Tensor

from adaptsamp.models import priors as P
from adaptsamp.models.priors import Hyperparameters

#: Squared distances (or anything of their shape): a numpy array or a Tensor.
SquaredDistances = TypeVar("SquaredDistances", np.ndarray, Tensor)


def lengthscale_options(use_priors: bool) -> dict[str, Any]:
    """The base kernel's lengthscale prior (LogNormal, or none) and its lower bound."""
    prior = LogNormalPrior(P.LENGTHSCALE_LOC, P.LENGTHSCALE_SCALE) if use_priors else None
    return {
        "lengthscale_prior": prior,
        "lengthscale_constraint": GreaterThan(P.MIN_LENGTHSCALE, transform=None),
    }


def scaled(base: Kernel, use_priors: bool) -> ScaleKernel:
    """``base`` times the signal variance, with its Gamma prior (or none)."""
    prior = GammaPrior(P.OUTPUTSCALE_CONCENTRATION, P.OUTPUTSCALE_RATE) if use_priors else None
    return ScaleKernel(base, outputscale_prior=prior)


class MapKernel(ABC):
    """A stationary isotropic kernel of the map, in every form a backend evaluates it.

    Subclasses are registered in :data:`~adaptsamp.models.kernels.KERNELS`; their
    constructor's keyword parameters are the kernel's options in a config
    (``model: {kernel: {name: matern, nu: 1.5}}``).
    """

    #: Whether the kernel is a product over the input axes of :meth:`axis_factor`
    #: (what the sparse backend's Kronecker lattice needs).
    separable: bool = False

    @abstractmethod
    def base_module(self, **lengthscale: Any) -> Kernel:
        """The GPyTorch base kernel (unit signal variance).

        Args:
            lengthscale: The lengthscale's prior and constraint, for the base
                kernel's constructor.
        """

    def module(self, use_priors: bool = True) -> ScaleKernel:
        """The GPyTorch module of a BoTorch model: ``ScaleKernel(base)`` with the hyperpriors.

        Args:
            use_priors: Put the LogNormal lengthscale and Gamma outputscale priors on.
        """
        return scaled(self.base_module(**lengthscale_options(use_priors)), use_priors)

    @abstractmethod
    def covariance(self, hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
        """``k`` from squared distances ``|q - q'|^2`` of any shape.

        Args:
            hp: Hyperparameters in the units of the distances.
            sqdist: Squared distances, a numpy array or a Tensor.

        Returns:
            The covariances, of the type and shape of ``sqdist``.
        """

    @abstractmethod
    def log_lengthscale_gradient(
        self, hp: Hyperparameters, sqdist: NDArray[np.float64], weighted: NDArray[np.float64]
    ) -> float:
        """``sum_ij W_ij dK_ij / d log l`` from ``weighted = W * K`` (elementwise).

        What the fast path's likelihood gradient needs of the kernel: with ``W =
        alpha alpha^T - A^{-1}`` the lengthscale's gradient is half of this.

        Args:
            hp: Hyperparameters in the units of the distances.
            sqdist: `m x m` squared distances.
            weighted: `m x m` ``W * K`` at ``hp``.
        """

    def axis_factor(self, a: Tensor, b: Tensor, lengthscale: Tensor | float) -> Tensor:
        """`len(a) x len(b)` correlations along one axis, of a :attr:`separable` kernel:
        ``k(p, q) = sigma_f^2 prod_axes axis_factor(p_axis, q_axis)``.

        Raises:
            NotImplementedError: If the kernel is not a product over axes.
        """
        raise NotImplementedError(f"{type(self).__name__} is not a product over axes")
