"""The Gibbs kernel: a squared exponential whose lengthscale varies over the workspace.

``k(q, q') = sigma_f^2 (2 l(q) l(q') / (l(q)^2 + l(q')^2))^(d/2) exp(-|q - q'|^2 /
(l(q)^2 + l(q')^2))`` (Gibbs 1997; Rasmussen and Williams, eq. 4.32), positive
semi-definite for any positive lengthscale field ``l``. Here the field is a small
network of radial basis functions on the unit square the GP's inputs are normalised
to, ``l(q) = l_0 exp(sum_j w_j phi_j(q))``, ``phi_j(q) = exp(-|q - c_j|^2 / (2 h^2))``
on a ``centres x centres`` grid of centres ``c_j`` ``h`` apart: ``l_0`` is the
lengthscale (with the map's lengthscale prior and bound), the weights ``w`` are
learned with it under a Normal(0, 1) prior (a field that varies by a factor ``e``
is a priori plausible, a hundredfold is not). With every weight 0 the field is
constant and the kernel is the squared exponential of lengthscale ``l_0``: a fit
starts there.

It is not stationary: the fast backend (closed forms of ``q - q'``) and the sparse
lattice (products over axes) cannot take it; the botorch backend fits it with
``fit_gpytorch_mll``. The reported lengthscale is ``l_0``; the weights are kept
with the fitted model between fits.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

import torch
from gpytorch.kernels import Kernel
from gpytorch.priors import NormalPrior
from pydantic import Field
from torch import Tensor

from adaptsamp.models.kernels.map_kernel import (
    MapKernel,
    SquaredDistances,
    lengthscale_options,
    scaled,
)
from adaptsamp.models.priors import Hyperparameters

#: The standard deviation of the Normal prior on each weight of the lengthscale field.
WEIGHT_PRIOR_SCALE = 1.0
#: Centres of the lengthscale field per axis a config may ask for.
Centres = Annotated[int, Field(strict=True, ge=2, le=12)]


class GibbsKernel(Kernel):
    """GPyTorch's side of :class:`Gibbs`: the kernel with its lengthscale field, inputs on
    the unit square (unit signal variance; a ``ScaleKernel`` adds it).

    Args:
        centres: Centres of the field's radial basis functions per axis.
        weights_prior: A prior on the field's weights, or None.
        kwargs: Passed on to GPyTorch's ``Kernel`` (the lengthscale's prior and constraint).
    """

    has_lengthscale = True
    is_stationary = False

    def __init__(self, centres: int = 4, weights_prior: Any = None, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        axis = torch.linspace(0.0, 1.0, centres)
        gx, gy = torch.meshgrid(axis, axis, indexing="ij")
        self.register_buffer("centres", torch.stack([gx.reshape(-1), gy.reshape(-1)], -1))
        self.width = 1.0 / (centres - 1)
        self.register_parameter("raw_weights", torch.nn.Parameter(torch.zeros(centres**2)))
        if weights_prior is not None:
            self.register_prior("weights_prior", weights_prior, "raw_weights")

    def lengthscale_field(self, x: Tensor) -> Tensor:
        """``l(x)`` at `... x n x d` points: `... x n`."""
        sq = ((x.unsqueeze(-2) - self.centres) ** 2).sum(-1)  # ... x n x J
        phi = torch.exp(-0.5 * sq / self.width**2)
        return self.lengthscale.reshape(()) * torch.exp(phi @ self.raw_weights)

    def forward(self, x1: Tensor, x2: Tensor, diag: bool = False, **params: Any) -> Tensor:
        """The correlations of `... x n x d` ``x1`` and `... x m x d` ``x2``."""
        l1, l2 = self.lengthscale_field(x1), self.lengthscale_field(x2)
        if diag:
            sq = ((x1 - x2) ** 2).sum(-1)
            total = l1**2 + l2**2
            prefactor = (2 * l1 * l2 / total) ** (x1.shape[-1] / 2)
            return prefactor * torch.exp(-sq / total)
        total = l1.unsqueeze(-1) ** 2 + l2.unsqueeze(-2) ** 2
        # From the differences, not GPyTorch's |x|^2 + |x'|^2 - 2 x.x': k(x, x') is then
        # k(x', x) to the last bit, and exact where points nearly coincide.
        sq = ((x1.unsqueeze(-2) - x2.unsqueeze(-3)) ** 2).sum(-1)
        prefactor = (2 * l1.unsqueeze(-1) * l2.unsqueeze(-2) / total) ** (x1.shape[-1] / 2)
        return prefactor * torch.exp(-sq / total)


@dataclass(frozen=True)
class Gibbs(MapKernel):
    """The Gibbs kernel: a squared exponential with a learned lengthscale field ``l(q) = l_0
    exp(network(q))`` over the workspace (non-stationary; the botorch backend's).

    Args:
        centres: The field's radial basis functions per axis, in [2, 12] (``centres^2``
            weights are learned).
    """

    centres: Centres = 4
    stationary = False

    def base_module(self, **lengthscale: Any) -> Kernel:
        """:class:`GibbsKernel` without a prior on its weights."""
        return GibbsKernel(self.centres, **lengthscale)

    def module(self, use_priors: bool = True) -> Kernel:
        """``ScaleKernel(GibbsKernel)``, with the weights' Normal prior if ``use_priors``."""
        prior = NormalPrior(0.0, WEIGHT_PRIOR_SCALE) if use_priors else None
        base = GibbsKernel(self.centres, weights_prior=prior, **lengthscale_options(use_priors))
        return scaled(base, use_priors)

    def covariance(self, hp: Hyperparameters, sqdist: SquaredDistances) -> SquaredDistances:
        """Not a function of distances: the kernel has only its GPyTorch module."""
        raise NotImplementedError("the Gibbs kernel is not a function of distances")

    def log_parameter_gradients(self, hp: Hyperparameters, sqdist: Any, W: Any, K: Any) -> Any:
        """Not on the fast path (the kernel is not a function of distances)."""
        raise NotImplementedError("the Gibbs kernel is not a function of distances")

    def learned_state(self, module: Kernel) -> dict[str, Tensor] | None:
        """The lengthscale field's weights."""
        return {"raw_weights": module.base_kernel.raw_weights.detach().clone()}  # type: ignore[union-attr]

    def restore(self, module: Kernel, state: dict[str, Tensor]) -> None:
        """Put the field's weights back."""
        with torch.no_grad():
            module.base_kernel.raw_weights.copy_(state["raw_weights"])  # type: ignore[union-attr]
