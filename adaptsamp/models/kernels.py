"""The map's kernels: the squared exponential in every form the implementations evaluate it.

``k(q, q') = sigma_f^2 exp(-|q - q'|^2 / (2 l^2))`` is written once per form:

- :func:`squared_exponential`, the closed form on squared distances (numpy
  arrays for the fast path's fits, tensors for its BoTorch model);
- :func:`se_kernel`, the GPyTorch module with the hyperpriors and constraints
  that BoTorch models compose (``ScaleKernel(RBFKernel)``).

Tests hold the two to each other (and to scikit-learn's, in ``benchmarks/sklearn_map.py``).
:data:`KERNELS` names the GPyTorch kernels a BoTorch-backed map may use; the fast path is
exact for ``se`` only.
"""

from __future__ import annotations

from typing import Any, Literal, TypeVar

import numpy as np
import torch
from gpytorch.constraints import GreaterThan
from gpytorch.kernels import Kernel, MaternKernel, RBFKernel, ScaleKernel
from gpytorch.priors import GammaPrior, LogNormalPrior
from torch import Tensor

from adaptsamp.models import priors as P
from adaptsamp.models.priors import Hyperparameters
from adaptsamp.registry import Registry

SquaredDistances = TypeVar("SquaredDistances", np.ndarray, Tensor)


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


def _scaled(base: Kernel, use_priors: bool) -> ScaleKernel:
    prior = GammaPrior(P.OUTPUTSCALE_CONCENTRATION, P.OUTPUTSCALE_RATE) if use_priors else None
    return ScaleKernel(base, outputscale_prior=prior)


def _lengthscale_options(use_priors: bool) -> dict[str, Any]:
    prior = LogNormalPrior(P.LENGTHSCALE_LOC, P.LENGTHSCALE_SCALE) if use_priors else None
    return {
        "lengthscale_prior": prior,
        "lengthscale_constraint": GreaterThan(P.MIN_LENGTHSCALE, transform=None),
    }


def se_kernel(use_priors: bool = True) -> ScaleKernel:
    """The squared exponential as a GPyTorch module, with BoTorch-style hyperpriors.

    Args:
        use_priors: Put the LogNormal lengthscale and Gamma outputscale priors on.
    """
    return _scaled(RBFKernel(**_lengthscale_options(use_priors)), use_priors)


def matern_kernel(
    nu: Literal[0.5, 1.5, 2.5],  # type: ignore[valid-type]
    use_priors: bool = True,
) -> ScaleKernel:
    """A scaled Matern kernel of smoothness ``nu`` with the SE kernel's priors.

    Args:
        nu: Smoothness: 0.5, 1.5 or 2.5.
        use_priors: As in :func:`se_kernel`.
    """
    return _scaled(MaternKernel(nu=nu, **_lengthscale_options(use_priors)), use_priors)


#: GPyTorch kernels of a BoTorch-backed map, by name: ``factory(use_priors=...)``.
KERNELS: Registry[ScaleKernel] = Registry("kernel", context=("use_priors",))
KERNELS.add("se", se_kernel, description="squared exponential (the study's kernel)")
KERNELS.add("matern52", matern_kernel, description="Matern, nu = 5/2", nu=2.5)
KERNELS.add("matern32", matern_kernel, description="Matern, nu = 3/2", nu=1.5)
